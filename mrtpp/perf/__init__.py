"""``mrtpp perf``: solve-time regression checks that compare like with like on whatever machine runs them.

- :mod:`mrtpp.perf.workloads`: the fixed, seeded workloads and their quality figures;
- :mod:`mrtpp.perf.worker`: the script that times one source tree's workloads on request;
- :mod:`mrtpp.perf.workers`: worker processes for one or two trees, repetitions interleaved;
- :mod:`mrtpp.perf.revisions`: the git checkout and revisions extracted from its history;
- :mod:`mrtpp.perf.check`: baseline files, paired ratios and the verdict;
- :mod:`mrtpp.perf.session`: one run of the command, from trees to verdict.
"""

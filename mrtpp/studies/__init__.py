"""The study kinds (:data:`mrtpp.bench.study.STUDY_KINDS`): each runs its experiment through ``bench/`` and
writes its report through ``report/``, talking to the user only through a
:class:`mrtpp.bench.study.StudyUi`."""

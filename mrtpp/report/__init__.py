"""Tables and plots, built from stored results and map files (never by rerunning anything)."""

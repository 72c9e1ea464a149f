"""What a person looks at after a plan, a run or a sweep: figures, pages and recordings.

- :mod:`~longtake.reports.plan_figure`: plan.png drawn from plain numbers (matplotlib, no planner);
- :mod:`~longtake.reports.plot_worker`: the child process that draws plan.png while the plan is computed;
- :mod:`~longtake.reports.plots`: plan.png and flight.png from a plan result and a flight log, the leg table;
- :mod:`~longtake.reports.html`: the helpers of the self-contained HTML pages;
- :mod:`~longtake.reports.run_page`: report.html of a plan or run folder;
- :mod:`~longtake.reports.sweep_page`: report.html of a sweep folder;
- :mod:`~longtake.reports.rerun`: flight.rrd for the Rerun viewer (``run --rerun``);
- :mod:`~longtake.reports.tune_figures`: the paper's Fig. 8 and Fig. 9 (``tune --figures``).
"""

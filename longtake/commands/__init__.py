"""The ``longtake`` command line: :mod:`~longtake.commands.main` parses and dispatches, one module
per subcommand (``check``, ``plan``, ``run``, ``tune``, ``sweep``, ``import_mission``,
``export_mission``, ``report``), each with ``register(sub)`` and ``run(args) -> int``;
:mod:`~longtake.commands.args` holds what several share (argument types, ``--budget``, the
scenario they load). The work itself lives in the packages the commands call."""

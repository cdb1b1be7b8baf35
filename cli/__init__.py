"""planetvib.cli: the ``planetvib`` command (argument parsing only): ``main.py`` assembles one module per command
(``_simulate.py``, ``_features.py``, ...: its parser beside its handler) over ``_common.py``, ``_args.py`` and
``_flags.py``."""

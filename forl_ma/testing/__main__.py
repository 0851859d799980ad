"""``python -m forl_ma.testing ENV_SPEC``: the FoRL compliance check (see :mod:`forl_ma.testing.check`)."""

from forl_ma.testing.check import main

raise SystemExit(main())

"""``python -m o3dbody``. Importing the package has already put o3dbody's
signal handlers in place (o3dbody.errors): SIGINT and SIGTERM during the
imports end the process with one line and exit 130 / 143; main() takes over
from there."""

from .cli import main

raise SystemExit(main())

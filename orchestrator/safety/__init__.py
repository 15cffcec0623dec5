"""Safety: the one bad-input error type, zip archives checked and extracted bounded, files
written whole, results folders checked and locked, Ctrl-C and SIGTERM, the machine's caps."""

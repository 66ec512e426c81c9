"""tapcolumn orchestration: config, deck rendering, engine runs, command line."""

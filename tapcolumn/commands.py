"""Engine-side subcommands of `tapcolumn` (render, tap); importing this registers them."""

"""One module per ``smembed reproduce`` experiment: ``run(config, out) -> Summary``."""

"""One module per ``vhwalkgen`` sub-command; each defines a click command named like the module."""

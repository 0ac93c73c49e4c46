"""Scenario files shipped with the package (TOML); ``vhwalkgen simulate NAME`` runs one."""

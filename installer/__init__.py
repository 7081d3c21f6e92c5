"""The plugin's Python packages: the check at load (deps) and the installer (install)."""

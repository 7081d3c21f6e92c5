"""QGIS entry point. Imports stay lazy: qgis_process loads many plugins and ours should cost
nothing until it is used."""


def classFactory(iface):  # noqa: N802 (QGIS API name)
    from .plugin import SemregPlugin

    return SemregPlugin(iface)

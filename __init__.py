"""QGIS entry point. Imports stay lazy: qgis_process loads many plugins and ours should cost
nothing until it is used, and it must load whatever Python packages are installed."""


def classFactory(iface):  # noqa: N802 (QGIS API name)
    from qgis.core import QgsApplication

    from .installer.deps import activate

    # packages the plugin's installer put into the profile come before any other copy
    activate(QgsApplication.qgisSettingsDirPath())
    from .plugin import SemregPlugin

    return SemregPlugin(iface)

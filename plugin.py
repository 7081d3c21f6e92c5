"""The plugin shell: registers the Processing provider (also headless, where iface is None)."""
from qgis.core import QgsApplication

from .processing.provider import SemregProvider


class SemregPlugin:
    def __init__(self, iface):
        self.iface = iface
        self.provider = None

    def initProcessing(self):  # noqa: N802 (QGIS API name)
        """Register the provider once; qgis_process calls only this, never initGui."""
        registry = QgsApplication.processingRegistry()
        if self.provider is None and registry.providerById(SemregProvider.ID) is None:
            provider = SemregProvider()
            # addProvider deletes the object when the id is taken; keep it only on success
            if registry.addProvider(provider):
                self.provider = provider

    def initGui(self):  # noqa: N802 (QGIS API name)
        self.initProcessing()

    def unload(self):
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None

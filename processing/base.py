"""Our own thin base class for the stage algorithms (QGIS's QgisAlgorithm is internal API).

An algorithm reads its parameters, calls one core function with a Progress bound to the
feedback, and returns its outputs. Engine errors become QgsProcessingException, so
qgis_process exits non-zero with the engine's message.
"""
from qgis.core import (QgsProcessingAlgorithm, QgsProcessingException,
                       QgsProcessingParameterDefinition)
from qgis.PyQt.QtCore import QCoreApplication

from ..core.errors import SemregError
from ..core.progress import Progress

HELP_URL = "https://github.com/semantic-registration/semantic_registration#readme"


class SemregAlgorithm(QgsProcessingAlgorithm):
    NAME = ""
    DISPLAY = ""
    GROUP = "Pipeline"
    HELP = ""

    def name(self):
        return self.NAME

    def displayName(self):  # noqa: N802 (QGIS API name)
        return self.tr(self.DISPLAY)

    def group(self):
        return self.tr(self.GROUP)

    def groupId(self):  # noqa: N802 (QGIS API name)
        return self.GROUP.lower().replace(" ", "_")

    def shortHelpString(self):  # noqa: N802 (QGIS API name)
        return self.tr(self.HELP)

    def helpUrl(self):  # noqa: N802 (QGIS API name)
        return HELP_URL

    def tr(self, text):
        return QCoreApplication.translate(type(self).__name__, text)

    def createInstance(self):  # noqa: N802 (QGIS API name)
        return type(self)()

    def addHelpedParameter(self, param, help_text, advanced=False):  # noqa: N802
        """Add a parameter with its help text (shown in the dialog and in qgis_process help)."""
        param.setHelp(self.tr(help_text))
        if advanced:
            param.setFlags(param.flags() | QgsProcessingParameterDefinition.Flag.FlagAdvanced)
        self.addParameter(param)

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        try:
            return self.run_stage(parameters, context, feedback)
        except SemregError as exc:
            raise QgsProcessingException(str(exc)) from exc

    def run_stage(self, parameters, context, feedback):
        raise NotImplementedError


def progress_for(feedback):
    """A core Progress that reports to, and is cancelled by, a Processing feedback."""
    return Progress(feedback.setProgress, feedback.isCanceled)

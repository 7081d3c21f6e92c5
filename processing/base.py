"""Our own thin base class for the stage algorithms (QGIS's QgisAlgorithm is internal API).

An algorithm reads its parameters, calls one core function with a Progress bound to the
feedback, and returns its outputs. Engine errors become QgsProcessingException, so
qgis_process exits non-zero with the engine's message.
"""
import os
import re

from qgis.core import (QgsProcessingAlgorithm, QgsProcessingException,
                       QgsProcessingParameterDefinition, QgsProcessingParameterEnum,
                       QgsProcessingParameterFolderDestination)
from qgis.PyQt.QtCore import QCoreApplication

from ..core.errors import SemregError
from ..core.progress import Progress
from ..installer.deps import problem_text, problems
from .labels import option_label

HELP_URL = "https://github.com/semantic-registration/semantic_registration#readme"


def first_missing(folder):
    """The outermost folder of `folder`'s path that does not exist yet ('' if it exists)."""
    folder = os.path.abspath(folder) if folder else ""
    missing = ""
    while folder and not os.path.exists(folder):
        missing, folder = folder, os.path.dirname(folder)
        if folder == missing:   # the root
            break
    return missing


def remove_empty_tree(folder):
    """Remove `folder` if it and its subfolders hold no file (what a failed run leaves)."""
    if not folder or not os.path.isdir(folder):
        return
    for root, _, names in os.walk(folder, topdown=False):
        if names or os.listdir(root):
            return
        os.rmdir(root)


def plain_help(text):
    """Help text safe from QGIS's HTML rendering: `<folder>` would vanish as an unknown tag,
    so placeholders in angle brackets get guillemets."""
    return re.sub(r"<([\w .:/-]+)>", "‹\\1›", text)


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
        # one context for the groups every algorithm shares
        return QCoreApplication.translate("SemregAlgorithm", self.GROUP)

    def groupId(self):  # noqa: N802 (QGIS API name)
        return self.GROUP.lower().replace(" ", "_")

    def shortHelpString(self):  # noqa: N802 (QGIS API name)
        return plain_help(self.tr(self.HELP))

    def helpUrl(self):  # noqa: N802 (QGIS API name)
        return HELP_URL

    def tr(self, text):
        return QCoreApplication.translate(type(self).__name__, text)

    def createInstance(self):  # noqa: N802 (QGIS API name)
        return type(self)()

    def addHelpedParameter(self, param, help_text, advanced=False):  # noqa: N802
        """Add a parameter with its help text (shown in the dialog and in qgis_process help)."""
        param.setHelp(plain_help(self.tr(help_text)))
        if isinstance(param, QgsProcessingParameterEnum):
            # readable options; the algorithm still reads the index, so nothing else changes
            param.setOptions([option_label(param.name(), o) for o in param.options()])
        if advanced:
            param.setFlags(param.flags() | QgsProcessingParameterDefinition.Flag.FlagAdvanced)
        self.addParameter(param)

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        unfit = problems()
        if unfit:   # a package outside its tested range: refuse rather than run untested
            raise QgsProcessingException(problem_text(unfit))
        # output folders this run creates: a failed run must not leave them behind empty
        new_folders = [first_missing(self.parameterAsString(parameters, d.name(), context))
                       for d in self.destinationParameterDefinitions()
                       if isinstance(d, QgsProcessingParameterFolderDestination)]
        try:
            return self.run_stage(parameters, context, feedback)
        except SemregError as exc:
            raise QgsProcessingException(str(exc)) from exc
        finally:
            for folder in new_folders:
                remove_empty_tree(folder)

    def run_stage(self, parameters, context, feedback):
        raise NotImplementedError

    def override_crs(self, parameters, context, name="CRS"):
        """WKT of an optional CRS parameter, or None when it is not set."""
        if parameters.get(name) in (None, ""):
            return None
        from .qgis_io import crs_strings   # needs the plugin's packages; the base must not

        crs = self.parameterAsCrs(parameters, name, context)
        return crs_strings(crs)[1] if crs.isValid() else None


def progress_for(feedback):
    """A core Progress that reports to, and is cancelled by, a Processing feedback."""
    return Progress(feedback.setProgress, feedback.isCanceled)


class MissingPackageAlgorithm(SemregAlgorithm):
    """Stands in for an algorithm whose module could not be imported (a package is missing or
    broken): listed under its own id and name, it refuses to run, naming the package and the
    installer, so a script or model calling it learns why."""

    def __init__(self, name, display, group, reason):
        super().__init__()
        self.NAME, self.DISPLAY, self.GROUP = name, display, group
        self.reason = reason
        self.HELP = reason

    def createInstance(self):  # noqa: N802 (QGIS API name)
        return MissingPackageAlgorithm(self.NAME, self.DISPLAY, self.GROUP, self.reason)

    def initAlgorithm(self, config=None):  # noqa: N802 (QGIS API name)
        pass

    def canExecute(self):  # noqa: N802 (QGIS API name)
        return False, self.reason

    def checkParameterValues(self, parameters, context):  # noqa: N802 (QGIS API name)
        return False, self.reason

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        raise QgsProcessingException(self.reason)

"""initGui/unload in a (stub) QGIS window, and the headless path without iface."""
from qgis.core import QgsApplication

from semantic_registration import classFactory
from semantic_registration.ui.control_points import ControlPointEditor
from semantic_registration.ui.dock import RegistrationDock


def test_init_gui_and_unload(qgis_iface, semreg_provider, monkeypatch):
    removed = {"docks": [], "menus": []}
    # pytest-qgis 2.1.0's iface stub lacks these two
    monkeypatch.setattr(qgis_iface, "removeDockWidget", removed["docks"].append, raising=False)
    monkeypatch.setattr(qgis_iface, "removePluginMenu",
                        lambda menu, action: removed["menus"].append(action.text()),
                        raising=False)
    plugin = classFactory(qgis_iface)
    plugin.initGui()
    names = ["Semantic Registration", "Control points", "Install Python packages…"]
    assert [a.text() for a in plugin.actions] == names
    assert plugin.toolbar_actions == plugin.actions[:2]
    # each action its own icon (the toolbar buttons were alike)
    images = [a.icon().pixmap(32, 32).toImage() for a in plugin.actions]
    assert all(not i.isNull() for i in images)
    assert images[0] != images[1] and images[1] != images[2]
    plugin.actions[0].trigger()
    plugin.actions[1].trigger()
    assert isinstance(plugin.dock, RegistrationDock) and isinstance(plugin.editor,
                                                                    ControlPointEditor)
    assert plugin.show_dock() is plugin.dock  # created once
    plugin.editor.set_picking(True)
    assert qgis_iface.mapCanvas().mapTool() is plugin.editor.tool
    dock, editor = plugin.dock, plugin.editor
    plugin.unload()
    assert removed["docks"] == [dock, editor]
    assert removed["menus"] == names
    assert qgis_iface.mapCanvas().mapTool() is None
    assert plugin.actions == [] and plugin.dock is None
    # the session's provider was registered before the plugin: unload leaves it alone
    assert QgsApplication.processingRegistry().providerById("semreg") is semreg_provider


def test_headless_plugin_has_no_gui(semreg_provider):
    plugin = classFactory(None)
    plugin.initProcessing()
    plugin.initGui()
    assert plugin.actions == [] and plugin.dock is None
    plugin.unload()

"""The `semreg:register` call the benches make through qgis_process (scripts/semreg-process):
a synthetic scene's ortho, point cloud and control points, the registered LAZ written."""
import os

PROCESS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts",
                       "semreg-process")


def command(alg, params):
    """The semreg-process command line running `alg` with `params` ({name: value})."""
    return [PROCESS, "--json", "run", alg, "--"] + [f"{k}={v}" for k, v in params.items()]


def register_params(scene, run):
    """Parameters of semreg:register on the scene in folder `scene`, writing into `run`."""
    return {"ORTHO": f"{scene}/ortho.tif", "POINTCLOUDS": f"{scene}/pointcloud.laz",
            "CONTROL_POINTS": f"{scene}/control_points.gpkg", "WRITE_REGISTERED": "true",
            "OUTPUT_FOLDER": run}

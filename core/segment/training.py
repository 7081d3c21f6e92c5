"""Training-data export (being written)."""
from ..progress import NO_PROGRESS


IMAGE_FORMATS = ("png", "jpg")


def export_training_tiles(raster, polygons_path, class_field, out_dir, tile=640, overlap=64,
                          split=0.2, seed=0, image_format="png", layer=None,
                          progress=NO_PROGRESS):
    raise NotImplementedError

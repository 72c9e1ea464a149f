"""The scenario's world: a park built with MjSpec (:mod:`.build`), its generated textures
(:mod:`.textures`) and the subject at each POI (:mod:`.subject`)."""
from .build import (DRAG_ACTUATORS, MODELS_DIR, SCENE_LANDMARKS, SCENE_XML, VEHICLE_XML, build_world, poi_geom_name,
                    rounded, world_spec)
from .subject import SubjectSpec, subject_geom_names, subject_points

__all__ = ["MODELS_DIR", "VEHICLE_XML", "SCENE_XML", "SCENE_LANDMARKS", "DRAG_ACTUATORS", "world_spec", "build_world",
           "poi_geom_name", "rounded", "SubjectSpec", "subject_geom_names", "subject_points"]

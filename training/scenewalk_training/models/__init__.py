"""The networks."""

from .mapper import Mapper, MapperContextExport, MapperDecoderExport
from .motion_cvae import MotionCVAE, MotionDecoderExport
from .path_refiner import PathRefiner, PathRefinerExport
from .place_refiner import PlaceRefiner, PlaceRefinerExport
from .pose_cvae import PoseCVAE, PoseDecoderExport
from .synthesizer import MotionSynthesizer, MotionSynthesizerExport

__all__ = ["Mapper", "MapperContextExport", "MapperDecoderExport", "MotionCVAE", "MotionDecoderExport", "MotionSynthesizer", "MotionSynthesizerExport",
           "PathRefiner", "PathRefinerExport", "PlaceRefiner", "PlaceRefinerExport", "PoseCVAE", "PoseDecoderExport"]

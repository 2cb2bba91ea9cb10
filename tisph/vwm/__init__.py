"""Virtual wave maker (thesis chapter 4): cells, transition layers, Level-0 record readers and recorder."""
from .plane import InflowPlane
from .records import ISPHRecord, Level0Source, SWELineSource, UniformSource, VWMRecorder
from .spec import WaveMakerSpec
from .wavemaker import VirtualWaveMaker

__all__ = ["InflowPlane", "ISPHRecord", "Level0Source", "SWELineSource", "UniformSource", "VWMRecorder", "VirtualWaveMaker",
           "WaveMakerSpec"]

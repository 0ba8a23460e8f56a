"""Feature pipelines: fitted once on training sequences, run batch or streaming."""

from apprentice._apprentice import Pipeline, StreamingPipeline

__all__ = ["Pipeline", "StreamingPipeline"]

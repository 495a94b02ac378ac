"""The values stage (``stage``): fits, findings, both models, their
comparison and the paper's numbers into values.json, checked against
``values.schema.json``.  Built on ``pipeline.analysis`` and ``pipeline.models``."""

"""From finished runs to numbers: the `analyse` stage (``stage``) writes the
tables; the readers, fits and the `mean ± err` module the later stages use.
Built on ``pipeline.run``."""

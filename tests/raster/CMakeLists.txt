# Tests of the raster layer.

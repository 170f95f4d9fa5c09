// The CPU rasterizer (being written).

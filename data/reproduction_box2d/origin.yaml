engine: box2d
preset: accurate

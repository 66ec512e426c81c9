engine: liggghts
preset: accurate

# Overlay on config/histograms.yaml for the soft engines (issue 16.4): the frictionless column
# only and 200 steady taps per Gamma (after 50 transient), about 20 core-minutes at `accurate`
# where the paper's 1000 would take 1.5 core-hours; a soft column rearranges at every tap, so
# 200 taps of a chain sample several packings (Box2D's frictionless chains keep one):
#   snakemake --configfile config/histograms.yaml config/histograms_soft.yaml \
#     --config engine=liggghts run=histograms_liggghts
scenes:
  - {H: 1.846, mu: 1.0e-5}
steady:
  widths: [1.846]
  gammas: [1.9, 5.1, 14.4]
  taps: 200
  transient: 50

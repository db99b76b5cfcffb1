# A small, fast study for tests and CI: a short track and two subsampled resolutions.
# Merged over config/config.yaml (snakemake --configfile config/test.yaml).
campaign:
  qc_track: {length_m: 1.5, width_m: 0.3}
  trailer_block:
    width_m: 0.3
    block_length_m: 0.5
    block_height_mm: 40
    ramp_angle_deg: 8.0
    approach_m: 0.1
    replica_keeps_unevenness: true
road:
  resolutions_mm: [5, 10]
  psd:
    segment_length_m: null
    window: hann
    iso_band_cpm: [0.011, 2.83]
    radial_bins: 40

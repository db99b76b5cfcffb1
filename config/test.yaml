# A small, fast study for tests and CI: a short track and two subsampled resolutions.
# Merged over config/config.yaml (snakemake --configfile config/test.yaml).
campaign:
  qc_track: {length_m: 1.0, width_m: 0.3}
  trailer_block:
    width_m: 0.3
    block_length_m: 0.4
    block_height_mm: 30
    ramp_angle_deg: 8.0
    approach_m: 0.1
    replica_keeps_unevenness: true
  # Half-resolution cameras with the same field: four times fewer pixels to render and correlate.
  stereo_rig:
    sections: [qc_track, trailer_block]
    baseline_m: 0.12
    mount_height_m: 0.5
    overlap: 0.5
    sensor_scale: 0.5
    calibration: {views: 12, spacing_mm: 20, circle_diameter_mm: 10}
    odometry: {scale_error_sd: 0.01, noise_mm: 2.0}
  # Four measured trailer runs at half tyre resolution (the full study: four, double), so the
  # diagnosis runs (it needs diagnosis.macro.training_repeats + 2).
  wft: {repeats: 4, locked_repeats: 4, tyre_resolution: half, start_x_m: -0.5}
  # The micro campaign in miniature (tests/test_micro_campaign.py generates it, about 10 s):
  # 80 mm strips (48 mm drags), one displacement per surface, two speeds and a
  # 0.1 mm true surface.
  micro:
    scan_targets: {concrete_strip_length_mm: 80, paving_strip_length_mm: 80}
    drag: {concrete_displacements_mm: [2], paving_displacements_mm: [3], speeds_m_min: [6, 12], true_step_mm: 0.1}
    rubber_rig: {speeds_m_min: [6, 12]}
    imprints: {displacements_mm: [2, 3]}
stereo:
  # A subset every other pixel: a quarter of the correlations, the same height accuracy on the
  # half-resolution images (0.19-0.21 mm rms on the stones either way).
  correlation: {subset_px: 21, step_px: 2, min_zncc: 0.8, depth_min_m: 0.35, depth_max_m: 0.7}
  interpolation: {step_mm: 1.0, radius_mm: 2.0, k: 8, power: 2.0}
road:
  resolutions_mm: [5, 10]
  psd:
    segment_length_m: null
    window: hann
    iso_band_cpm: [0.011, 2.83]
    radial_bins: 40
vehicle:
  trailer_run: {start_x_m: -0.5}
  study:
    quarter_car_speeds_kmh: [5, 15]
    tyre_resolution_roads_mm: [1]
# One resampling per scan (the full study: five).
friction:
  resolutions_mm: [0.24]
# The diagnosis in miniature: two channels, one half-sine term per ramp, no enveloping, axle-mode or
# run-out candidate (nor a cross slope: its channel, mx_N_m, is not diagnosed) (5 sensitivity jobs; tests/test_diagnosis_trailer_effects.py runs those in-process).
diagnosis:
  macro: {channels: [fz_N, fy_N], profile_terms: 1, enveloping_probe_factor: null, axle_mode_frequencies_Hz: [],
          runout_orders: []}

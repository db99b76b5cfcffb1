# The full study on the embedded virtual test site. Every key is described (with units
# and defaults) in workflow/schemas/config.schema.yaml.
seed: 20240613

campaign:
  # A folder holding campaign.yaml (docs/campaign.md). null: generate the virtual site
  # into results/campaign/ from the parameters below.
  path: null
  name: virtual_belgian_site
  paving:
    sett_length_mm: 130
    sett_width_mm: 130
    sett_size_sd_mm: 8
    joint_width_mm: [10, 25]
    position_jitter_mm: 3
    rotation_sd_deg: 2.0
    crown_mm: 6
    crown_sd_mm: 2
    tilt_sd_deg: 1.5
    height_offset_sd_mm: 3
    arris_radius_mm: 8
    joint_depth_mm: 15
    joint_fill_rms_mm: 2
  unevenness:
    iso_class: D
    gd0_m3: 6.0e-4
    waviness: 2.0
    grid_step_mm: 25
    max_frequency_cpm: 4.0
  textures:
    granite: {rms_mm: 0.25, hurst: 0.8, rolloff_wavelength_mm: 10, cutoff_wavelength_mm: 0.01}
    concrete: {rms_mm: 0.12, hurst: 0.8, rolloff_wavelength_mm: 5, cutoff_wavelength_mm: 0.01}
    ramp_plate: {rms_mm: 0.005, hurst: 0.8, rolloff_wavelength_mm: 5, cutoff_wavelength_mm: 0.05}
    floor: {rms_mm: 0.3, hurst: 0.8, rolloff_wavelength_mm: 20, cutoff_wavelength_mm: 0.05}
  qc_track: {length_m: 5.0, width_m: 0.5}
  trailer_block:
    width_m: 0.5
    block_length_m: 1.0
    block_height_mm: 60
    ramp_angle_deg: 8.0
    approach_m: 0.3
    replica_keeps_unevenness: true
  concrete_block: {length_m: 0.25, width_m: 0.25, tilt_sd_deg: 0.2}
  profilometer:
    sections: [qc_track, trailer_block]
    dx_mm: 1.0
    noise_rms_mm: 0.05
    dropout_slope_deg: 60
    dropout_probability: 0.3
  stereo_rig:
    sections: [qc_track, trailer_block]
    baseline_m: 0.12
    mount_height_m: 0.5
    overlap: 0.5
    sensor_scale: 1.0
    calibration: {views: 14, spacing_mm: 20, circle_diameter_mm: 10}
    flatness: {views: 3, plate_along_mm: 400, plate_across_mm: 630, flatness_um: 3.0, offset_mm: 20, height_sd_mm: 5, tilt_sd_deg: 0.5}
    odometry: {scale_error_sd: 0.01, noise_mm: 2.0}

stereo:
  calibration: {min_views: 8, max_rms_px: 0.5, rectify_alpha: 0.0}
  flatness: {use: true, degree: 4, reject_sigma: 4.0}
  correlation: {subset_px: 11, step_px: 2, min_zncc: 0.8, depth_min_m: 0.35, depth_max_m: 0.7}
  registration:
    max_features: 4000
    ratio: 0.75
    lookup_radius_px: 3.0
    ransac_threshold_mm: 1.0
    ransac_iterations: 500
    min_inliers: 20
    refine_max_slope_deg: 5.0
  interpolation: {step_mm: 1.0, radius_mm: 1.5, k: 8, power: 2.0}
  ramp_model: {min_measured_fraction: 0.5, edge_window_mm: 30, top_percentile: 75}

road:
  source: auto
  sections: null
  resolutions_mm: [5, 10, 15]
  subsample_method: block_average
  block_min_valid_fraction: 0.5
  psd:
    segment_length_m: 2.5
    window: hann
    iso_band_cpm: [0.011, 2.83]
    radial_bins: 60
  iri:
    speed_kmh: 80.0
    max_gap_mm: 20
  crg:
    fill_holes: true

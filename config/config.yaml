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
  # The physical trailer of the site and its towed runs over the trailer block, recorded
  # by wheel-force transducers on both hubs (docs/campaign.md). These are the measured
  # world's true properties; vehicle.trailer below holds the model's.
  trailer:
    body_mass_kg: 700
    body_inertia_kg_m2: [250, 600, 700]
    cg_ahead_of_axle_m: 0.25
    cg_height_m: 0.6
    hitch_ahead_of_axle_m: 2.6
    hitch_height_m: 0.45
    track_m: 1.6
    unsprung_mass_kg: 50
    wheel_mass_kg: 32
    wheel_spin_inertia_kg_m2: 1.6
    spring_N_per_m: 60000
    damper_Ns_per_m: 3000
  tyre: {}
  wft:
    # Four repeats: two fit the diagnosis's candidates, two judge them (docs/diagnosis.md).
    repeats: 4
    # Four more with both wheels locked (skid runs, same speed): free rolling cannot show the
    # ramp plate's friction; a sliding tyre's -Fx/Fz measures it (docs/diagnosis.md).
    locked_repeats: 4
    speed_kmh: 5
    tyre_resolution: double
    true_road_step_mm: 1.0
    simulation_rate_Hz: 4000
    start_x_m: -1.0
    end_margin_m: 0.2
    track_y_sd_mm: 10
    start_mark_sd_mm: 20
    sensor: {sample_rate_Hz: 2000, anti_alias_cutoff_Hz: 400, filter_order: 4, force_noise_N: 5.0, moment_noise_N_m: 1.0, force_offset_sd_N: 20.0, moment_offset_sd_N_m: 3.0, encoder_counts_per_rev: 4096}
    # The thesis's own named causes of the trailer's errors: the hand-made ramps are not the
    # planes the ramp model makes of them, and the painted ramp plate grips less than the
    # paving (docs/campaign.md lists every effect).
    effects:
      - {name: ramp_unevenness, rms_mm: 1.5, min_wavelength_mm: 120, max_wavelength_mm: 500}
      - {name: ramp_friction, mu: 0.5}
  # The micro-texture and friction campaign of the thesis's bench (docs/campaign.md): laser
  # scans of the concrete block and of two paving setts with their joint, tread-block drag
  # tests on both with thermal frames before and after each, hysteresis logs, imprints and
  # the thermal camera's calibration. Each surface's drag tests are one generation job.
  micro:
    # false leaves the bench out of the campaign (and of campaign.yaml).
    enabled: true
    ambient_C: 20.0
    tread_block: {length_mm: 32, width_mm: 20, height_mm: 10}
    laser_scanner: {step_mm: 0.12, spot_diameter_um: 120, height_resolution_um: 10.2, noise_rms_um: 3.0, dropout_slope_deg: 60, dropout_probability: 0.5, supersample: 4}
    scan_targets: {concrete_strip_length_mm: null, concrete_strip_width_mm: 40, concrete_drag_line_y_mm: 0, paving_section: trailer_block, paving_strip_length_mm: 200, paving_strip_width_mm: 40}
    drag:
      concrete_displacements_mm: [1, 2, 3]
      paving_displacements_mm: [2, 3]
      speeds_m_min: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
      repeats: 1
      sample_rate_Hz: 1000
      true_step_mm: 0.02
    rubber_rig: {speeds_m_min: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12], compression_mm: 2, amplitude_mm: 3, motion: triangular, n_cycles: 5, sample_rate_Hz: 500}
    imprints: {displacements_mm: [1, 2, 3], scale_line_length_mm: 50}
    thermal: {calibration_interval_s: 120, calibration_duration_s: 7200, water_start_C: 70, reference_accuracy_C: 2.0}
    # The thesis's named cause on the bench: cold rubber warming up over the first block. The
    # tread starts every run 8 K below the room and warms over about 40 mm of sliding.
    effects:
      - {name: rubber_warmup, deficit_K: 8.0, length_mm: 40}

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
    # Pairs after a dead-reckoned gap (the ramp plates) tied to the layout's rises (docs/stereo.md).
    profile_tie: {enabled: true, margin_mm: 20, min_points: 2000, min_extent_mm: 100, max_heave_mm: 50, max_tilt_deg: 3}
  interpolation: {step_mm: 1.0, radius_mm: 1.5, k: 8, power: 2.0}
  ramp_model: {min_measured_fraction: 0.5, edge_window_mm: 30, top_percentile: 75, plate: ruled, min_edge_span_mm: 100}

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
    radial_tile_length_m: 10.0
  iri:
    speed_kmh: 80.0
    max_gap_mm: 20
  crg:
    fill_holes: true

vehicle:
  # The model's trailer (estimates for a single-axle light test trailer; the schema gives
  # each source). The quarter car is one wheel of it (docs/vehicle.md).
  trailer:
    body_mass_kg: 700
    body_inertia_kg_m2: [250, 600, 700]
    cg_ahead_of_axle_m: 0.25
    cg_height_m: 0.6
    hitch_ahead_of_axle_m: 2.6
    hitch_height_m: 0.45
    track_m: 1.6
    unsprung_mass_kg: 50
    wheel_mass_kg: 32
    wheel_spin_inertia_kg_m2: 1.6
    spring_N_per_m: 60000
    damper_Ns_per_m: 3000
  # Overrides of the tyre's parameters (roadtex/vehicle/tyre.py documents each default).
  tyre: {}
  simulation:
    output_rate_Hz: 2000
    max_travel_per_step_mm: 1.0
    min_substeps: 1
    max_suspension_travel_m: 0.15
    max_tilt_deg: 30
    max_hitch_error_mm: 10
  quarter_car_run: {section: qc_track, start_x_m: 0.2, end_margin_m: 0.2, track_y_m: null}
  trailer_run: {section: trailer_block, start_x_m: -1.0, end_margin_m: 0.2, track_y_m: null, flat_reference_surfaces: [floor], level: true}
  study:
    quarter_car_speeds_kmh: [5, 10, 15, 60]
    trailer_speed_kmh: 5
    tyre_resolution_roads_mm: [1, 15]
  comparison:
    step_mm: 1.0
    exclude_start_m: 0.25
    exclude_end_m: 0.0
    paving_surfaces: [granite_paving, granite_paving_replica]
    max_shift_mm: 100

# The friction stage (docs/friction.md): laser scans to top-topography spectra, the rubber
# from the hysteresis test and the imprints, the thermal camera, the force-table
# experiments and the Heinrich/Klueppel and Persson estimates, Tables 6-9.
friction:
  # Resamplings of each laser scan (Tables 7 and 9); the scan's own step is always kept.
  resolutions_mm: [0.144, 0.168, 0.192, 0.216, 0.24]
  scan: {fill_max_gap_points: 5, resample_order: 3}
  estimate:
    drag_step_mm: 1.0
    cut_fraction_of_rms: 0.5
    area_correction: divide
    psd_bins: null
    psd_window: hann
    min_valid_fraction: 0.9
    lambda_min_steps: 2.0
    tg_C: -40.0
    poisson_ratio: 0.5
    n_omega: 201
    n_projection: 96
    persson_gamma: 1.0
    n_q: 201
    n_phi: 32
  rubber: {E_glassy_Pa: 1.0e+10, E_rubbery_Pa: 1.0e+7, prony_decades: 6.0, prony_decades_bounds: [2.0, 14.0], prony_branches_per_decade: 2.0, poisson_ratio: 0.5, reference_temperature_C: 20.0}
  temperature_source: after
  experiment: {min_fz_N: 15.0, position_step_mm: 1.0}
  tables: {estimator: klueppel, rubber_model: zener, resolution_displacement_mm: null}

# The diagnosis (docs/diagnosis.md): named causes as small model extensions, fitted on
# training repeats and judged on held-out ones against the noise floor of the repeats.
diagnosis:
  significance_z: 2.33
  min_gain_pct: 0.2
  max_causes: 4
  macro:
    road_resolution_mm: 1
    tyre_resolution: standard
    training_repeats: 2
    channels: [fz_N, fx_N, fy_N, mx_N_m, my_N_m, mz_N_m]
    profile_channel: fz_N
    tyre_sensitivities: {vertical_stiffness_N_per_m: 1.1, ring_damping_N_s_per_m: 1.5}
    tyre_factor_range: [0.5, 2.0]
    friction_surfaces: [ramp_plate]
    friction_probe_mu: 0.5
    friction_mu_range: [0.05, 2.0]
    gain_segment_ratio: 2.0
    crosstalk_sources: [fx_N, fy_N, fz_N]
    crosstalk_max: 0.1
    profile_surfaces: [ramp_plate]
    profile_terms: 8
    profile_probe_mm: 1.0
    profile_max_amplitude_mm: 20.0
    cross_slope_surfaces: [ramp_plate]
    cross_slope_channel: mx_N_m
    cross_slope_probes_mm_per_m: [-60, -40, -20, -10, 10, 20, 40, 60]
    runout_orders: [1, 2]
    runout_probe_mm: 0.5
    runout_max_mm: 3.0
    runout_min_angle_spread_deg: 30.0
    axle_mode_frequencies_Hz: [6.0, 7.6, 9.5, 12.0, 15.1, 19.0, 24.0, 30.2, 38.0, 48.0]
    axle_mode_probe_masses_kg: [4.0, 12.0]
    axle_mode_damping_ratio: 0.05
    axle_mode_max_mass_kg: 15.0
    enveloping_probe_factor: 2.0
    enveloping_factor_range: [0.2, 5.0]
  micro:
    estimator: persson
    rubber_model: prony
    training_speeds_m_min: null
    start_region_mm: 40
    shift_range_decades: [-3.0, 3.0]
    shift_step_decades: 0.25
    ratio_shift_step_decades: 0.5
    loss_scale_range: [0.05, 20.0]
    master_shift_range_decades: [0.0, 0.0]
    loss_slope_range: [-1.0, 1.0]
    loss_slope_step: 0.05
    tg_range_C: [-70.0, -15.0]
    tg_step_K: 2.5
    warmup_length_range_mm: [2.0, 200.0]
    adhesion: {peak_range_log10_m_s: [-5.0, -1.0], peak_step_decades: 0.25, width_decades: 1.5, max_mu: 2.0}
    fine_texture: {tail: surface, from_steps: 4.0, fit_decades: 0.5, lambda_min_range_mm: [0.005, 0.24], n_grid: 10}
    partial_contact: {edge_drop_range_mm: [0.0, 5.0], edge_drop_step_mm: 0.25, max_pressure_factor: 3.0, pressure_step_decades: 0.1, load_check_factor: 1.5, load_check_slack_mm: 0.5, cop_check_factor: 1.5, cop_check_slack_mm: 0.25}

# The claims scorecard (results/tables/claims.{csv,md}): the thesis's own tables, relative to
# this workflow's folder; where they are not found the scorecard leaves their column empty.
claims:
  thesis_tables_dir: ../shared/thesis/tables

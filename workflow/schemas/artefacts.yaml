# Every artefact the workflow writes under results/, with what a healthy one holds
# (roadtex/artefacts.py explains the fields). tests/test_workflow.py checks the test config's
# run against it: a file nobody declared, a missing column, an emptied table, NaN where a
# value must be, a range a physical quantity cannot leave or a blank figure fails CI.
# Ranges are physical bounds (a force, a percentage, a friction coefficient), not the values
# of one run: they catch a broken stage, not a changed result.

ignore:
  - results/logs/**
  - results/benchmarks/**
  # the generated campaign: its manifest and readers validate it (roadtex/campaign)
  - results/campaign/**
  - results/report.html
  # benchmark outputs (bench/*.py), not the workflow's
  - results/tables/*_benchmark.csv

units:
  suffixes: [_mm, _m, _N, _N_m, _pct, _kmh, _m_min, _m_s, _s, _Hz, _rad, _deg, _C, _K, _Pa, _m2, _m3,
             _m4, _px, _m_per_km, _N_per_m, _N_s_per_m, _Pa_s, _radpm, _cpm, _m_per_px, _m_per_min]
  dimensionless: [nx, ny, n_repeats, round, substeps, real_time_factor, no_contact_fraction, missing_fraction,
                  modelled_fraction, stone_coverage, psd_max_deviation, psd_max_deviation_filled_grid, repeat,
                  n_runs, n_speeds, n_samples, n_cycles, waviness, window_valid_fraction, valid_fraction, status,
                  counts_mean, target_psd_max_deviation, target_stone_coverage,
                  "/mu_.*/", "/log10_aT_.*/", "/r[0-2][0-2]/",
                  # in the unit of the row's main_parameter / the effect's own parameter
                  value, value_se, true_value, found_value]

artefacts:
  # --- roads -------------------------------------------------------------------------------
  - path: results/road/*/grid_*mm.npz
    kind: npz
    arrays:
      z_m: {ndim: 2, min_size: 100, min_finite_fraction: 0.5, min: -0.5, max: 0.5}
      modelled: {ndim: 2, min_size: 100}
      meta_json: {}
  - path: results/road/*/metrics_*mm.json
    kind: json
    keys: [section, dx_mm, dy_mm, nx, ny, rms_height_mm, gd0_m3, iso_class, waviness, iri_mean_m_per_km,
           missing_fraction, modelled_fraction, length_m, subsample_method, source, psd2d_tiles,
           psd2d_tile_length_m]
    values:
      psd2d_tiles: {min: 1, max: 100000}
      dx_mm: {min: 0.01, max: 100}
      rms_height_mm: {min: 0, max: 200}
      missing_fraction: {min: 0, max: 1}
      modelled_fraction: {min: 0, max: 1}
      length_m: {min: 0.05, max: 10000}
  - path: results/road/*/psd_*mm.parquet
    kind: parquet
    min_rows: 5
    units: true
    columns:
      n_cpm: {finite: true, min: 0}
      gd_m3: {finite: true, min: 0}
  - path: results/road/*/psd2d_*mm.parquet
    kind: parquet
    min_rows: 5
    units: true
    columns:
      q_radpm: {finite: true, min: 0}
      c_m4: {min: 0, min_finite_fraction: 0.5}
  - path: results/road/*/road_*mm.crg
    kind: text
    min_bytes: 1000
    contains: ["$CT", "$ROAD_CRG", "$KD_DEFINITION"]
  - path: results/figures/road_*_*mm.png
    kind: png
    min_width: 600
    min_height: 400

  # --- stereo ------------------------------------------------------------------------------
  - path: results/stereo/calibration.json
    kind: json
    optional: true
    keys: [K1_px, D1, K2_px, D2, R, T_m, baseline_m, rms_stereo_px, image_size_px, views]
    values:
      baseline_m: {min: 0.01, max: 2}
      rms_stereo_px: {min: 0, max: 2}
  - path: results/stereo/disparity_bias.json
    kind: json
    optional: true
    keys: [model, degree, terms, rectification]
  - path: results/stereo/*/clouds.npz
    kind: npz
    optional: true
    arrays:
      pair_ids: {ndim: 1}
      valid_fraction: {ndim: 1, finite: true, min: 0, max: 1}
      points_0: {ndim: 2, min_size: 3000, finite: true}
  - path: results/stereo/*/grid.npz
    kind: npz
    optional: true
    arrays:
      z_m: {ndim: 2, min_size: 10000, min_finite_fraction: 0.5, min: -0.5, max: 0.5}
      modelled: {ndim: 2}
  - path: results/stereo/*/poses.csv
    kind: csv
    optional: true
    min_rows: 2
    columns:
      pair_id: {type: text}
      "/r[0-2][0-2]/": {finite: true, min: -1.000001, max: 1.000001}
      tx_m: {finite: true}
      odometry_m: {finite: true}
  - path: results/stereo/*/report.json
    kind: json
    optional: true
    keys: [pairs, points, grid_shape, registered_length_m, modelled_fraction, registration]
    values:
      registered_length_m: {min: 0.05, max: 1000}
      modelled_fraction: {min: 0, max: 1}
  - path: results/validation/stereo_*.json
    kind: json
    optional: true
    keys: [section, pass, rms_stereo_px, focal_error_pct, baseline_error_pct, stone_rms_error_mm, stone_coverage,
           psd_max_deviation, drift_end_mm]
    values:
      stone_rms_error_mm: {min: 0, max: 50}
      stone_coverage: {min: 0, max: 1}
  - path: results/validation/road_*.json
    kind: json
    optional: true
  - path: results/tables/measurement_accuracy.csv
    kind: csv
    optional: true
    units: true
    columns:
      section: {type: text}
      rms_stereo_px: {finite: true, min: 0, max: 2}
      focal_error_pct: {finite: true, min: 0}
      baseline_error_pct: {finite: true, min: 0}
      alignment_yaw_deg: {finite: true, min: -90, max: 90}
      stone_rms_error_mm: {finite: true, min: 0, max: 50}
      stone_coverage: {finite: true, min: 0, max: 1}
      drift_end_mm: {finite: true, min: 0}
      "/pass_.*/": {type: bool}
  - path: results/figures/measurement_accuracy.png
    kind: png
    optional: true
    min_width: 600
    min_height: 400

  # --- vehicle ---------------------------------------------------------------------------------
  - path: results/vehicle/quarter_car/*/series.parquet
    kind: parquet
    min_rows: 50
    units: true
    columns:
      time_s: {finite: true, min: 0}
      distance_m: {finite: true}
      wheel_fz_N: {finite: true, min: 0, max: 50000}
      "/wheel_f[xy]_N/": {finite: true, min: -50000, max: 50000}
      "/wheel_m[xyz]_N_m/": {finite: true, min: -20000, max: 20000}
      wheel_angle_rad: {finite: true}
      wheel_in_contact: {type: bool}
  - path: results/vehicle/trailer/*/series.parquet
    kind: parquet
    min_rows: 50
    units: true
    columns: &trailer_series
      time_s: {finite: true, min: 0}
      distance_m: {finite: true}
      "/(left|right)_fz_N/": {finite: true, min: 0, max: 50000}
      "/(left|right)_f[xy]_N/": {finite: true, min: -50000, max: 50000}
      "/(left|right)_m[xyz]_N_m/": {finite: true, min: -20000, max: 20000}
      "/(left|right)_angle_rad/": {finite: true}
  - path: results/vehicle/measured/*/series.parquet
    kind: parquet
    min_rows: 50
    units: true
    columns: *trailer_series
  - path: results/vehicle/measured/*/run.json
    kind: json
    keys: [measurement, repeat, speed_kmh, sample_rate_Hz, section, segments, measured_wheel]
    values:
      sample_rate_Hz: {min: 1, max: 1000000}
  - path: results/vehicle/*/*/run.json
    kind: json
    keys: [vehicle, section, speed_kmh, road_resolution_mm, stable, message, dt_s, substeps, wall_time_s, segments,
           measured_wheel]
    values:
      speed_kmh: {min: 0.1, max: 300}
      dt_s: {min: 0, max: 0.1}
  - path: results/figures/vehicle/*.png
    kind: png
    min_width: 800
    min_height: 500

  # --- vehicle tables (Tables 2-5) and their sidecars ------------------------------------------
  - path: results/tables/table2_tyre_resolution.csv
    kind: csv
    units: true
    columns:
      window: {type: text}
      channel: {type: text}
      tyre_resolution: {type: text}
      "/road_[0-9.]+mm_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/table3_quarter_car_road_resolution.csv
    kind: csv
    units: true
    columns:
      window: {type: text}
      channel: {type: text}
      "/road_[0-9.]+mm_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/quarter_car_speed.csv
    kind: csv
    units: true
    columns:
      window: {type: text}
      channel: {type: text}
      "/speed_[0-9.]+kmh_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/table4_trailer_sim_vs_experiment.csv
    kind: csv
    units: true
    columns:
      window: {type: text}
      channel: {type: text}
      "/road_[0-9.]+mm_pct/": {min: 0, min_finite_fraction: 1}
      "/road_[0-9.]+mm_spread_pct/": {min: 0}
      "/road_[0-9.]+mm_max_abs_offset_mm/": {min: 0}
      n_repeats: {finite: true, min: 1}
  - path: results/tables/table5_trailer_sim_vs_1mm_sim.csv
    kind: csv
    units: true
    columns:
      window: {type: text}
      channel: {type: text}
      "/road_[0-9.]+mm_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/table[2-9]_*.json
    kind: json
    keys: [table, config_sha256, seed, python, packages, git, config]
  - path: results/tables/quarter_car_speed.json
    kind: json
    keys: [table, config_sha256, seed, python, packages, git, config]
  - path: results/tables/vehicle_runs.csv
    kind: csv
    units: true
    columns:
      vehicle: {type: text}
      road_mm: {finite: true, min: 0}
      speed_kmh: {finite: true, min: 0}
      stable: {type: bool}
      dt_s: {finite: true, min: 0}
      wall_time_s: {finite: true, min: 0}
      no_contact_fraction: {finite: true, min: 0, max: 1}
      min_fz_N: {min: 0}
      max_fz_N: {min: 0}

  # --- friction --------------------------------------------------------------------------------
  - path: results/friction/scans/*/native.npz
    kind: npz
    arrays: &scan_arrays
      z_m: {ndim: 2, min_size: 1000, min_finite_fraction: 0.9, min: -0.05, max: 0.05}
      dx_m: {finite: true, min: 0.000001, max: 0.01}
      dy_m: {finite: true, min: 0.000001, max: 0.01}
  - path: results/friction/scans/*/resampled_*mm.npz
    kind: npz
    arrays: *scan_arrays
  - path: results/friction/scans/*/native.json
    kind: json
    keys: [dx_m, dy_m, valid_fraction, filled_fraction, shape, measurement]
    values:
      valid_fraction: {min: 0, max: 1}
  - path: results/friction/spectra/*/*mm.npz
    kind: npz
    arrays:
      x_m: {ndim: 1, finite: true}
      q_radpm: {ndim: 1, finite: true, min: 0}
      C_m4: {ndim: 2, min: 0, min_finite_fraction: 0.5}
      rms_top_m: {ndim: 1, min: 0}
      valid_fraction: {ndim: 1, min: 0, max: 1}
  - path: results/friction/spectra/*/*mm_psd.csv
    kind: csv
    min_rows: 5
    units: true
    columns:
      q_radpm: {finite: true, min: 0}
      C_m4: {finite: true, min: 0}
  - path: results/friction/rubber/damping.csv
    kind: csv
    units: true
    columns:
      speed_m_min: {finite: true, min: 0}
      speed_m_s: {finite: true, min: 0}
      damping_N_s_per_m: {finite: true, min: 0}
      viscosity_Pa_s: {finite: true, min: 0}
      tau_zener_s: {finite: true, min: 0}
      fz_mean_N: {finite: true, min: 0}
  - path: results/friction/rubber/contact_area.csv
    kind: csv
    units: true
    columns:
      measurement: {type: text}
      displacement_mm: {finite: true, min: 0}
      contact_area_m2: {finite: true, min: 0, max: 0.01}
      scale_m_per_px: {finite: true, min: 0}
  - path: results/friction/rubber/rubber.json
    kind: json
    keys: [params, prony, test, zener]
  - path: results/friction/thermal/calibration.json
    kind: json
    keys: [a_C, b_C_per_count, c_C_per_count2, rms_C, count_min, count_max]
    values:
      rms_C: {min: 0, max: 5}
  - path: results/friction/thermal/calibration_points.csv
    kind: csv
    min_rows: 5
    units: true
    columns:
      frame: {type: text}
      time_s: {finite: true, min: 0}
      reference_T_C: {finite: true, min: -50, max: 200}
      counts_mean: {finite: true, min: 0}
      fitted_T_C: {finite: true, min: -50, max: 200}
      residual_K: {finite: true, min: -10, max: 10}
  - path: results/friction/thermal/temperatures.csv
    kind: csv
    units: true
    columns:
      run: {type: text}
      surface: {type: text}
      displacement_mm: {finite: true, min: 0}
      speed_m_min: {finite: true, min: 0}
      T_before_C: {finite: true, min: -50, max: 200}
      T_after_C: {finite: true, min: -50, max: 200}
      rise_K: {finite: true, min: -50, max: 200}
      extrapolated: {type: bool}
  - path: results/friction/experiment/*/runs.csv
    kind: csv
    units: true
    columns:
      run: {type: text}
      surface: {type: text}
      displacement_mm: {finite: true, min: 0}
      speed_m_min: {finite: true, min: 0}
      fz_mean_N: {finite: true, min: 0}
      mu_steady: {finite: true, min: 0, max: 5}
      mu_peak: {finite: true, min: 0, max: 10}
      # the block is 32 mm long: its centre of pressure lies within half of it (the test campaign
      # states the table's origin, so the column must have values)
      cop_offset_mm: {min: -16, max: 16, min_finite_fraction: 1.0}
  - path: results/friction/experiment/*/positions.parquet
    kind: parquet
    units: true
    columns:
      displacement_mm: {finite: true, min: 0}
      speed_m_min: {finite: true, min: 0}
      x_m: {finite: true}
      mu_experimental: {min: 0, max: 5, min_finite_fraction: 0.1}
      n_runs: {finite: true, min: 0}
  - path: results/friction/experiment/*/trend.parquet
    kind: parquet
    units: true
    columns:
      displacement_mm: {finite: true, min: 0}
      x_m: {finite: true}
      mu_trend: {min: 0, max: 5, min_finite_fraction: 0.1}
      n_speeds: {finite: true, min: 0}
  - path: results/friction/estimate/*/d*mm_v*mpm_*mm.parquet
    kind: parquet
    units: true
    columns:
      x_m: {finite: true}
      # estimates are positive; their size is the comparison's business, not the schema's
      "/mu_(klueppel|persson)_(zener|prony)/": {min: 0, min_finite_fraction: 0.9}
      rms_top_m: {min: 0}
      window_valid_fraction: {min: 0, max: 1}
  - path: results/friction/estimate/*/d*mm_v*mpm_*mm.json
    kind: json
    keys: [surface, displacement_mm, speed_m_min, resolution_mm, conditions, models, dx_m]
  - path: results/figures/friction/*.png
    kind: png
    min_width: 600
    min_height: 400

  # --- friction tables (Tables 6-9) ------------------------------------------------------------
  - path: results/tables/table[68]_*_displacement.csv
    kind: csv
    units: true
    columns:
      velocity_m_per_min: {finite: true, min: 0}
      "/disp[0-9.]+_estimation_pct/": {min: 0, min_finite_fraction: 1}
      "/disp[0-9.]+_experimental_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/table[79]_*_resolution.csv
    kind: csv
    units: true
    columns:
      velocity_m_per_min: {finite: true, min: 0}
      "/res_[0-9.]+mm_pct/": {min: 0, min_finite_fraction: 1}
  - path: results/tables/friction_models.csv
    kind: csv
    units: true
    columns:
      surface: {type: text}
      displacement_mm: {finite: true, min: 0}
      model: {type: text}
      mean_error_pct: {finite: true, min: 0}
      experimental_mean_error_pct: {finite: true, min: 0}
  - path: results/tables/friction_conditions.csv
    kind: csv
    units: true
    columns:
      surface: {type: text}
      fz_N: {finite: true, min: 0}
      contact_area_m2: {finite: true, min: 0}
      sigma0_Pa: {finite: true, min: 0}
      temperature_C: {finite: true, min: -50, max: 200}
      "/mu_.*_mean/": {min: 0}

  # --- diagnosis -------------------------------------------------------------------------------
  - path: results/diagnosis/macro.json
    kind: json
    optional: true
    keys: [channels, extension, sensor_gains, sensor_crosstalk, training_repeats, profile_channel]
  - path: results/diagnosis/macro/*/*/series.parquet
    kind: parquet
    optional: true
    min_rows: 50
    units: true
    columns: *trailer_series
  - path: results/diagnosis/macro/*/*/run.json
    kind: json
    optional: true
    keys: [vehicle, stable, message, extension]
  - path: results/diagnosis/macro/extended/series.parquet
    kind: parquet
    optional: true
    min_rows: 50
    units: true
    columns: *trailer_series
  - path: results/diagnosis/macro/extended/run.json
    kind: json
    optional: true
    keys: [vehicle, stable, message, extension, sensor_gains, sensor_crosstalk]
  - path: results/diagnosis/micro.json
    kind: json
    optional: true
    keys: [accepted, rounds, cases, error_before_pct, error_after_pct, extension, model]
  - path: results/diagnosis/micro_extended.parquet
    kind: parquet
    optional: true
    units: true
    columns:
      surface: {type: text}
      training: {type: bool}
      x_m: {finite: true}
      mu_measured: {min: 0, max: 5}
      mu_baseline: {min: 0, min_finite_fraction: 0.9}
      mu_extended: {min: 0, min_finite_fraction: 0.9}
  - path: results/tables/diagnosis_macro.csv
    kind: csv
    optional: true
    units: true
    columns: &verdicts
      candidate: {type: text}
      accepted: {type: bool}
      passed: {type: bool}
      round: {finite: true, min: 0}
      # NaN for a candidate that could not be fitted (its reason says why)
      heldout_before_pct: {min: 0}
      reason: {type: text}
  - path: results/tables/diagnosis_micro.csv
    kind: csv
    optional: true
    units: true
    columns: *verdicts
  - path: results/tables/diagnosis_validation.csv
    kind: csv
    optional: true
    columns:
      stage: {type: text}
      effect: {type: text}
      verdict: {type: text}
  - path: results/figures/diagnosis/*.png
    kind: png
    optional: true
    min_width: 600
    min_height: 400

  # --- summaries, claims, report pages ----------------------------------------------------------
  - path: results/tables/road_summary.csv
    kind: csv
    units: true
    columns:
      section: {type: text}
      dx_mm: {finite: true, min: 0}
      nx: {finite: true, min: 1}
      ny: {finite: true, min: 1}
      rms_height_mm: {finite: true, min: 0}
      missing_fraction: {finite: true, min: 0, max: 1}
      iri_m_per_km: {min: 0}
  - path: results/tables/claims.csv
    kind: csv
    min_rows: 10
    columns:
      claim: {type: text}
      statement: {type: text}
      metric: {type: text}
      agree: {type: any}
  - path: results/tables/*.md
    kind: text
    contains: ["# ", "| --- |"]
  - path: results/report/tables/*.html
    kind: text
    contains: ["<h1>", "<table>", "</html>"]

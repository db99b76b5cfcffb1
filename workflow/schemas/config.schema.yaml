$schema: "https://json-schema.org/draft/2020-12/schema"
title: roadtex study configuration
description: >
  Every key of config/config.yaml. Lengths carry their unit in the key name
  (_m, _mm), frequencies in cycles per metre (_cpm), speeds in km/h (_kmh).
  Defaults are those of the full study (config/config.yaml), except the measured world's
  hidden effects (campaign.wft.effects, campaign.micro.effects: none) and its locked-wheel
  repeats (campaign.wft.locked_repeats: 0), which a campaign config states when it wants them.
type: object
additionalProperties: false
required: [seed, campaign, stereo, road, vehicle, friction, diagnosis]
properties:
  seed:
    type: integer
    minimum: 0
    default: 20240613
    description: Master seed of everything random (virtual site, instruments).

  claims:
    type: object
    additionalProperties: false
    default: {}
    description: The claims scorecard (roadtex/tables/claims.py, results/tables/claims.{csv,md}).
    properties:
      thesis_tables_dir:
        type: string
        default: ../shared/thesis/tables
        description: "The thesis's Tables 2-9 as CSV, relative to the workflow's folder (or absolute). Read when the rule runs; where the folder is not there the scorecard's thesis_tables column stays empty. The files are the rule's inputs: a change of them re-runs the scorecard."

  campaign:
    type: object
    description: Where the measurements come from, and the virtual test site that generates them by default.
    additionalProperties: false
    required: [path]
    properties:
      path:
        type: [string, "null"]
        default: null
        description: >
          Folder of a campaign to process (holding campaign.yaml, docs/campaign.md),
          relative to the working directory. null generates the virtual test site
          into results/campaign/ from the keys below, which are then the only ones used.
      name: {type: string, default: virtual_belgian_site, description: Name written into the generated manifest.}
      paving:
        type: object
        description: Belgian paving geometry (granite setts in staggered rows across the track).
        additionalProperties: false
        properties:
          sett_length_mm: {type: number, exclusiveMinimum: 0, default: 130, description: Mean sett length along the track.}
          sett_width_mm: {type: number, exclusiveMinimum: 0, default: 130, description: Mean sett width across the track.}
          sett_size_sd_mm: {type: number, minimum: 0, default: 8, description: Standard deviation of sett length and width.}
          joint_width_mm:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [10, 25]
            description: Range [min, max] of joint widths (uniform).
          position_jitter_mm: {type: number, minimum: 0, default: 3, description: Uniform +- jitter of sett centres.}
          rotation_sd_deg: {type: number, minimum: 0, default: 2.0, description: Standard deviation of sett rotation about z.}
          crown_mm: {type: number, minimum: 0, default: 6, description: Mean crown height of a sett top (centre above edges).}
          crown_sd_mm: {type: number, minimum: 0, default: 2, description: Standard deviation of crown height.}
          tilt_sd_deg: {type: number, minimum: 0, default: 1.5, description: Standard deviation of sett-top tilt in x and y.}
          height_offset_sd_mm: {type: number, minimum: 0, default: 3, description: Standard deviation of sett height offsets.}
          arris_radius_mm: {type: number, exclusiveMinimum: 0, default: 8, description: Radius of the worn, rounded sett edges.}
          joint_depth_mm: {type: number, exclusiveMinimum: 0, default: 15, description: Depth of the joint fill below the nominal sett-top plane.}
          joint_fill_rms_mm: {type: number, minimum: 0, default: 2, description: Roughness of the grit in the joints.}
      unevenness:
        type: object
        description: Long-wave unevenness added to the paving (isotropic field with an ISO 8608 profile PSD).
        additionalProperties: false
        properties:
          iso_class: {enum: [A, B, C, D, E, F, G, H], default: D, description: ISO 8608 class whose geometric-mean Gd(n0) sets the unevenness.}
          gd0_m3: {type: [number, "null"], exclusiveMinimum: 0, default: 6.0e-4, description: "Gd(n0) of the unevenness in m^3, overriding iso_class when given. The default (lower half of class D) leaves room for the setts and joints, whose own short-wave content lifts the measured profile PSD; the measured class of the default paving is D (tests/test_site.py)."}
          waviness: {type: number, exclusiveMinimum: 0, default: 2.0, description: Exponent w of Gd(n) = Gd(n0) (n/n0)^-w.}
          grid_step_mm: {type: number, exclusiveMinimum: 0, default: 25, description: Step of the coarse grid the field is synthesised on.}
          max_frequency_cpm: {type: number, exclusiveMinimum: 0, default: 4.0, description: Highest spatial frequency of the unevenness (the setts make the rest).}
      textures:
        type: object
        description: Self-affine micro textures (isotropic PSD with a roll-off plateau; Persson convention).
        additionalProperties: false
        properties:
          granite: {$ref: "#/$defs/texture"}
          concrete: {$ref: "#/$defs/texture"}
          ramp_plate: {$ref: "#/$defs/texture"}
          floor: {$ref: "#/$defs/texture"}
      qc_track:
        type: object
        description: The quarter-car track of Belgian paving.
        additionalProperties: false
        properties:
          length_m: {type: number, exclusiveMinimum: 0, default: 5.0, description: Track length (the thesis measured 5 m).}
          width_m: {type: number, exclusiveMinimum: 0, default: 0.5, description: Track width (a 245-series tyre is about 0.25 m wide).}
      trailer_block:
        type: object
        description: The 1 m paving replica block with smooth on and off ramps for the trailer.
        additionalProperties: false
        properties:
          width_m: {type: number, exclusiveMinimum: 0, default: 0.5, description: Width of the block lane.}
          block_length_m: {type: number, exclusiveMinimum: 0, default: 1.0, description: Length of the paving replica (the thesis used 1 m).}
          block_height_mm: {type: number, exclusiveMinimum: 0, default: 60, description: Height of the block's nominal sett-top plane above the floor.}
          ramp_angle_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 10, default: 8.0, description: Ramp angle (the thesis's ramps were under 10 degrees).}
          approach_m: {type: number, minimum: 0, default: 0.3, description: Flat floor before the on-ramp and after the off-ramp.}
          replica_keeps_unevenness: {type: boolean, default: true, description: The cast keeps the long-wave unevenness of the moulded stretch.}
      concrete_block:
        type: object
        description: The flat concrete block of the friction tests.
        additionalProperties: false
        properties:
          length_m: {type: number, exclusiveMinimum: 0, default: 0.25, description: Block length along the drag direction.}
          width_m: {type: number, exclusiveMinimum: 0, default: 0.25, description: Block width.}
          tilt_sd_deg: {type: number, minimum: 0, default: 0.2, description: Standard deviation of the block's tilt on the table.}
      profilometer:
        type: object
        description: Virtual road profilometer writing OpenCRG scans.
        additionalProperties: false
        properties:
          sections:
            type: array
            items: {enum: [qc_track, trailer_block, concrete_block]}
            minItems: 1
            uniqueItems: true
            default: [qc_track, trailer_block]
            description: Sections the profilometer scans.
          dx_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Scan step in both directions.}
          noise_rms_mm: {type: number, minimum: 0, default: 0.05, description: White height noise.}
          dropout_slope_deg: {type: number, minimum: 0, maximum: 90, default: 60, description: Surfaces steeper than this may return no height.}
          dropout_probability: {type: number, minimum: 0, maximum: 1, default: 0.3, description: Probability of a dropout on such a surface.}

      stereo_rig:
        type: object
        description: Virtual stereo rig (two Point Grey Chameleon cameras, 6 mm lenses) behind the wheel.
        additionalProperties: false
        properties:
          sections:
            type: array
            items: {enum: [qc_track, trailer_block]}
            uniqueItems: true
            default: [qc_track, trailer_block]
            description: Sections the rig photographs (empty for none).
          baseline_m: {type: number, exclusiveMinimum: 0, default: 0.12, description: Distance between the optical centres.}
          mount_height_m: {type: number, exclusiveMinimum: 0, default: 0.5, description: Height of the rig above the road; the optical axes converge there.}
          overlap: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5, description: Along-track overlap of successive fields.}
          sensor_scale:
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 1.0
            description: "1: the Chameleon's 1296 x 964 px of 3.75 um; below 1, a coarser sensor with the same field (fast test runs)."
          calibration:
            type: object
            description: The calibration session.
            additionalProperties: false
            properties:
              views: {type: integer, minimum: 3, default: 14, description: Poses of the printed asymmetric circle sheet.}
              spacing_mm: {type: number, exclusiveMinimum: 0, default: 20, description: "Grid spacing s: circles at ((2j + i mod 2) s, i s)."}
              circle_diameter_mm: {type: number, exclusiveMinimum: 0, default: 10, description: Printed circle diameter.}
          flatness:
            type: object
            description: "Flatness reference of the calibration session: a speckle-painted granite surface plate on the floor under the rig, imaged a few times to measure the rig's own systematic depth error."
            additionalProperties: false
            properties:
              views: {type: integer, minimum: 0, default: 3, description: Image pairs of the plate (0 leaves the reference out of the campaign).}
              plate_along_mm: {type: number, exclusiveMinimum: 0, default: 400, description: Plate size along the track direction of the rig (image y).}
              plate_across_mm: {type: number, exclusiveMinimum: 0, default: 630, description: Plate size across (image x); it must cover the field.}
              flatness_um: {type: number, minimum: 0, default: 3.0, description: "Certified flatness (peak to valley; DIN 876 grade 00 for 630 x 400 mm is about 3 um); the plate's true bow is drawn within it."}
              offset_mm: {type: number, minimum: 0, default: 20, description: Largest shift of the rig over the plate between views.}
              height_sd_mm: {type: number, minimum: 0, default: 5, description: Spread of the rig height over the plate between views.}
              tilt_sd_deg: {type: number, minimum: 0, default: 0.5, description: Spread of the rig attitude between views.}
          odometry:
            type: object
            description: The trailer's wheel encoder.
            additionalProperties: false
            properties:
              scale_error_sd: {type: number, minimum: 0, default: 0.01, description: Relative scale error of a run (tyre radius).}
              noise_mm: {type: number, minimum: 0, default: 2.0, description: Error of each increment between pairs.}
      trailer:
        $ref: "#/$defs/trailer"
        description: The site's physical trailer (true properties of the measured world; the model's are vehicle.trailer).
      tyre:
        type: object
        default: {}
        description: >
          The site's physical tyre: overrides of the tyre parameters (names and defaults in
          roadtex/vehicle/tyre.py, TyreParams); {} is the default tyre.
      wft:
        type: object
        description: >
          Towed runs of the site's trailer over the trailer block, left wheel on the block,
          right wheel on the floor beside it, recorded by a wheel-force transducer on each hub
          (wft/*.csv). Each repeat is a reference-fidelity simulation on the true road through
          the sensor model (docs/campaign.md).
        additionalProperties: false
        properties:
          repeats: {type: integer, minimum: 0, default: 4, description: "Runs recorded (0 leaves the wheel forces out of the campaign); each is its own generation job. The macro diagnosis needs diagnosis.macro.training_repeats + 2."}
          locked_repeats: {type: integer, minimum: 0, default: 0, description: "Locked-wheel (skid) runs recorded besides: both wheels braked to a stop and the trailer towed over the block at the same speed, so the tyres slide and the measured wheel's -Fx/Fz is the road's friction (a change of friction that free rolling cannot show). Each is its own generation job; the macro diagnosis uses them (their skid_mu channel) when there are training_repeats + 2."}
          speed_kmh: {type: number, exclusiveMinimum: 0, default: 5, description: Towing speed (the thesis's 5 km/h).}
          tyre_resolution: {enum: [half, standard, double], default: double, description: Tyre resolution of the measured world's simulation.}
          true_road_step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Grid step of the true road the measured world's tyre rolls on.}
          simulation_rate_Hz: {type: number, exclusiveMinimum: 0, default: 4000, description: "Rate of the true signals fed to the sensor model: the physics step is 1/rate (0.25 ms) or smaller (vehicle.simulation.max_travel_per_step_mm); at least twice the sensor's rate."}
          start_x_m: {type: number, default: -1.0, description: Axle position at the start, section x (negative is a lead-in on the level approach).}
          end_margin_m: {type: number, minimum: 0, default: 0.2, description: The run ends with the axle this far before the section end.}
          track_y_sd_mm: {type: number, minimum: 0, default: 10, description: Spread of the towed wheel's lateral track between repeats (driver).}
          start_mark_sd_mm: {type: number, minimum: 0, default: 20, description: Error of the light-gate start mark that gives the log's x_start_m (the pipeline aligns by cross-correlation).}
          sensor:
            type: object
            description: The wheel-force transducers (roadtex/site/instruments/wft.py documents each value).
            additionalProperties: false
            properties:
              sample_rate_Hz: {type: number, exclusiveMinimum: 0, default: 2000, description: Logging rate.}
              anti_alias_cutoff_Hz: {type: number, exclusiveMinimum: 0, default: 400, description: Cut-off of the causal Butterworth anti-alias filter.}
              filter_order: {type: integer, minimum: 1, default: 4, description: Order of that filter.}
              force_noise_N: {type: number, minimum: 0, default: 5.0, description: White noise rms of each force channel.}
              moment_noise_N_m: {type: number, minimum: 0, default: 1.0, description: White noise rms of each moment channel.}
              force_offset_sd_N: {type: number, minimum: 0, default: 20.0, description: Spread of the zero offset left on a force channel after taring (one draw per run).}
              moment_offset_sd_N_m: {type: number, minimum: 0, default: 3.0, description: Spread of the zero offset of a moment channel.}
              encoder_counts_per_rev: {type: integer, minimum: 1, default: 4096, description: Resolution of the wheel-angle encoder.}
          effects:
            type: array
            default: []
            description: >
              Physical effects added to the measured world only (docs/campaign.md lists them);
              written to truth/, never read by processing.
            items: {type: object}
      micro:
        type: object
        description: >
          The micro-texture and friction campaign (thesis chapter 3; docs/campaign.md): laser
          scans, tread-block drag tests with thermal frames, hysteresis logs, imprints and the
          thermal calibration, written under micro/ by the micro_* generation parts
          (roadtex/site/instruments/micro_campaign.py). A key left out takes the default given
          here (the instrument module's own, except enabled: without a micro block a campaign
          config called from Python has no bench).
        additionalProperties: false
        properties:
          enabled: {type: boolean, default: true, description: "Generate the micro campaign (its parts and manifest entries); false leaves the bench out."}
          ambient_C: {type: number, default: 20.0, description: "Room temperature of the bench: the rubber's temperature before each drag, the concrete under the thermal camera and the end point of the water glass's cooling."}
          tread_block:
            type: object
            description: The tread block of every test (drag, hysteresis, imprints).
            additionalProperties: false
            properties:
              length_mm: {type: number, exclusiveMinimum: 0, default: 32, description: Length along the drag direction (the thesis's contact length).}
              width_mm: {type: number, exclusiveMinimum: 0, default: 20, description: Width across the drag (estimate).}
              height_mm: {type: number, exclusiveMinimum: 0, default: 10, description: Rubber thickness (estimate).}
          laser_scanner:
            type: object
            description: The virtual Acuity AR700-8 triangulation laser on a CNC (roadtex/site/instruments/laser_scanner.py).
            additionalProperties: false
            properties:
              step_mm: {type: number, exclusiveMinimum: 0, default: 0.12, description: CNC grid step in both directions (thesis).}
              spot_diameter_um: {type: number, minimum: 0, default: 120, description: 1/e^2 intensity diameter of the laser spot.}
              height_resolution_um: {type: number, minimum: 0, default: 10.2, description: Height quantisation step (the AR700-8's resolution; 0 switches it off).}
              noise_rms_um: {type: number, minimum: 0, default: 3.0, description: White height noise (estimate).}
              dropout_slope_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90, default: 60, description: Slopes steeper than this may lose the spot.}
              dropout_probability: {type: number, minimum: 0, maximum: 1, default: 0.5, description: Fraction of the points beyond that slope lost.}
              supersample: {type: integer, minimum: 1, default: 4, description: Sub-spot lattice points per spot diameter of the spot average.}
          scan_targets:
            type: object
            description: The scanned strips; the drag tests run along their centre lines.
            additionalProperties: false
            properties:
              concrete_strip_length_mm: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: Length of the concrete strip along x, centred on the block (null is the whole block, 250 mm).}
              concrete_strip_width_mm: {type: [number, "null"], exclusiveMinimum: 0, default: 40, description: Width of the concrete strip (a tread block plus margin; null is the whole block).}
              concrete_drag_line_y_mm: {type: number, default: 0, description: Lateral position of the concrete strip's centre line (0 is the block's centre line).}
              paving_section: {enum: [trailer_block, qc_track], default: trailer_block, description: Section holding the paving strip (the trailer block's paving replica, or the quarter-car track).}
              paving_strip_length_mm: {type: number, exclusiveMinimum: 0, default: 200, description: Length of the paving strip along x over two setts and the joint between them.}
              paving_strip_width_mm: {type: number, exclusiveMinimum: 0, default: 40, description: Width of the paving strip.}
          drag:
            type: object
            description: The drag tests on the force table (roadtex/site/instruments/force_table.py).
            additionalProperties: false
            properties:
              concrete_displacements_mm:
                type: array
                items: {type: number, exclusiveMinimum: 0}
                default: [1, 2, 3]
                description: Vertical displacements on the concrete block (thesis; empty for none).
              paving_displacements_mm:
                type: array
                items: {type: number, exclusiveMinimum: 0}
                default: [2, 3]
                description: Vertical displacements on the paving (thesis; empty for none).
              speeds_m_min:
                type: array
                items: {type: number, exclusiveMinimum: 0}
                minItems: 1
                default: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
                description: CNC feed speeds of every displacement (thesis, m/min).
              repeats: {type: integer, minimum: 1, default: 1, description: Runs per displacement and speed.}
              sample_rate_Hz: {type: number, exclusiveMinimum: 0, default: 1000, description: Force-table logging rate (estimate).}
              true_step_mm: {type: number, exclusiveMinimum: 0, default: 0.02, description: "Step of the true surface the friction truth is computed on; must divide 1 mm and the block length (the laser's 0.12 mm is one of the effects the study finds)."}
              overrides:
                type: object
                default: {}
                description: >
                  Other parameters of the measured world's drag tests, by their DragTestSpec
                  names in roadtex/site/instruments/force_table.py (SI units, e.g.
                  persson: {n_q: 201, n_phi: 32}); a parameter that has its own key above is refused here.
          effects:
            type: array
            default: []
            description: >
              Physical effects of the bench's measured world only (docs/campaign.md lists them:
              rubber_warmup, rubber_tg, adhesion, partial_contact); written to truth/effects.yaml,
              never read by processing.
            items: {type: object, required: [name], properties: {name: {enum: [rubber_warmup, rubber_tg, adhesion, partial_contact]}}}
          rubber_rig:
            type: object
            description: The hysteresis test of the tread block (roadtex/site/instruments/rubber_rig.py).
            additionalProperties: false
            properties:
              speeds_m_min:
                type: array
                items: {type: number, exclusiveMinimum: 0}
                minItems: 1
                default: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
                description: CNC feed speeds, one log each (thesis, m/min).
              compression_mm: {type: number, exclusiveMinimum: 0, default: 2, description: Vertical compression of the block (thesis).}
              amplitude_mm: {type: number, exclusiveMinimum: 0, default: 3, description: Tangential amplitude (thesis, +- 3 mm).}
              motion: {enum: [triangular, sinusoidal], default: triangular, description: Constant feed with instant reversals (a CNC feed move) or sinusoidal.}
              n_cycles: {type: integer, minimum: 1, default: 5, description: Logged cycles per speed (estimate).}
              sample_rate_Hz: {type: number, exclusiveMinimum: 0, default: 500, description: Logging rate (estimate).}
          imprints:
            type: object
            description: Photographs of the painted block's imprints on paper.
            additionalProperties: false
            properties:
              displacements_mm:
                type: [array, "null"]
                items: {type: number, exclusiveMinimum: 0}
                default: [1, 2, 3]
                description: Displacements imprinted, one photograph each (null is every drag displacement).
              scale_line_length_mm: {type: number, exclusiveMinimum: 0, default: 50, description: Length of the scale line drawn beside the imprint (estimate).}
          thermal:
            type: object
            description: The thermal camera (FLIR Lepton, raw counts) and its calibration against a FLIR ThermaCAM on a glass of cooling water.
            additionalProperties: false
            properties:
              calibration_interval_s: {type: number, exclusiveMinimum: 0, default: 120, description: Time between calibration images (thesis, every two minutes).}
              calibration_duration_s: {type: number, exclusiveMinimum: 0, default: 7200, description: Length of the calibration series (four cooling time constants, to about 0.9 K above the room).}
              water_start_C: {type: number, default: 70, description: Temperature of the hot water at the first image (estimate); must exceed ambient_C.}
              reference_accuracy_C: {type: number, exclusiveMinimum: 0, default: 2.0, description: Stated accuracy of the reference camera (ThermaCAM datasheet, +- 2 C); its session bias is drawn within it.}
  stereo:
    type: object
    description: Stereo processing (calibration, correlation, registration, interpolation, ramp model).
    additionalProperties: false
    properties:
      calibration:
        type: object
        description: Calibration of each camera and of the pair.
        additionalProperties: false
        properties:
          min_views: {type: integer, minimum: 3, default: 8, description: Fewest views with the pattern found in both images.}
          max_rms_px: {type: number, exclusiveMinimum: 0, default: 0.5, description: Largest acceptable stereo reprojection RMS.}
          rectify_alpha: {type: number, minimum: 0, maximum: 1, default: 0.0, description: cv2.stereoRectify alpha (0 keeps only valid pixels).}
      flatness:
        type: object
        description: "Correction of the rig's systematic disparity error measured on the campaign's flat reference plate (docs/stereo.md)."
        additionalProperties: false
        properties:
          use: {type: boolean, default: true, description: Correct road disparities when the campaign has a stereo_rig flatness measurement.}
          degree: {type: integer, minimum: 2, maximum: 8, default: 4, description: "Highest total degree of the bias polynomial in the image position (constant and linear terms are the plate planes')."}
          reject_sigma: {type: number, exclusiveMinimum: 0, default: 4.0, description: Plate points farther from the fit than this many robust standard deviations are left out.}
      correlation:
        type: object
        description: Subset image correlation on rectified pairs (SGBM only as an integer seed).
        additionalProperties: false
        properties:
          subset_px: {type: integer, minimum: 5, default: 11, description: "Subset size (odd). Also the spatial resolution: 11 px (3.4 mm of road) keeps 84 % of the PSD of 5-10 mm waves on the virtual paving, 17 px 71 %, 31 px halves it (docs/stereo.md)."}
          step_px: {type: integer, minimum: 1, default: 2, description: Spacing of correlated points (2 px is about 0.6 mm of road).}
          min_zncc: {type: number, minimum: -1, maximum: 1, default: 0.8, description: Points with a lower zero-normalised correlation are rejected.}
          depth_min_m: {type: number, exclusiveMinimum: 0, default: 0.35, description: Nearest road distance searched.}
          depth_max_m: {type: number, exclusiveMinimum: 0, default: 0.7, description: Farthest road distance searched.}
      registration:
        type: object
        description: Registration of successive pairs by tracked features and a rigid fit.
        additionalProperties: false
        properties:
          max_features: {type: integer, minimum: 10, default: 4000, description: SIFT features per left image.}
          ratio: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.75, description: Lowe ratio test.}
          lookup_radius_px: {type: number, exclusiveMinimum: 0, default: 3.0, description: Dense points within this distance give a feature its 3-D position.}
          ransac_threshold_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Inlier distance of the rigid RANSAC.}
          ransac_iterations: {type: integer, minimum: 10, default: 500, description: RANSAC draws.}
          min_inliers: {type: integer, minimum: 3, default: 20, description: A pair with fewer inliers fails registration.}
          refine_max_slope_deg: {type: number, exclusiveMinimum: 0, maximum: 90, default: 5.0, description: "The dense refinement of a link's height and tilt uses overlap points whose local surface is within this angle of level: on steeper relief the forward- and backward-looking views disagree (docs/stereo.md)."}
          profile_tie:
            type: object
            description: "Each run of feature-registered pairs after a dead-reckoned gap (after the run the road frame is levelled on) is moved rigidly (heave, pitch, roll about the centre of its points on level segments, with everything chained after it) to put the mean plane of its points on segments without a rise_m onto the level the rises before them add up to (docs/stereo.md). The in-plane errors stay."
            additionalProperties: false
            default: {}
            properties:
              enabled: {type: boolean, default: true, description: Off keeps the chained poses (a road whose grade after a gap the layout does not state).}
              margin_mm: {type: number, minimum: 0, default: 20, description: Points are taken this far inside a level segment's ends.}
              min_points: {type: integer, minimum: 3, default: 2000, description: A run with fewer points on level segments is left as chained.}
              min_extent_mm: {type: number, exclusiveMinimum: 0, default: 100, description: "A run whose points on level segments span less than this along or across the road is tied in height only (a narrow strip leaves its tilt undetermined)."}
              max_heave_mm: {type: number, exclusiveMinimum: 0, default: 50, description: A larger height correction means the layout and the measurement disagree (the rule fails naming the pairs).}
              max_tilt_deg: {type: number, exclusiveMinimum: 0, maximum: 45, default: 3, description: Same for the pitch or roll correction.}
      interpolation:
        type: object
        description: Capped inverse-distance weighting of the merged clouds onto the road grid.
        additionalProperties: false
        properties:
          step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Grid step of the reconstructed road.}
          radius_mm: {type: number, exclusiveMinimum: 0, default: 1.5, description: Nodes with no point this close stay holes.}
          k: {type: integer, minimum: 1, default: 8, description: Nearest points per node.}
          power: {type: number, exclusiveMinimum: 0, default: 2.0, description: Inverse-distance exponent.}
      ramp_model:
        type: object
        description: Completion of ramps the rig could not measure (docs/stereo.md).
        additionalProperties: false
        properties:
          min_measured_fraction: {type: number, minimum: 0, maximum: 1, default: 0.5, description: A ramp measured on less than this share is modelled entirely.}
          edge_window_mm: {type: number, exclusiveMinimum: 0, default: 30, description: Measured road on each side that sets the plate's end levels.}
          top_percentile: {type: number, minimum: 0, maximum: 100, default: 75, description: Percentile of the edge heights taken as the level (sett tops on a paving edge).}
          plate:
            enum: [ruled, lanes]
            default: ruled
            description: "ruled: each plate edge a straight line across the road fitted to the lanes' edge levels, the plate straight between them across the lanes both edges have levels for (a stiff plate); lanes: every lane straight between its own edge levels (copies the edge setts' crowns along the plate: the modelled ramps leaned 20-30 mm/m where the true plates are level)."
          min_edge_span_mm: {type: number, exclusiveMinimum: 0, default: 100, description: "A ruled edge needs lane levels spanning at least this across the road; otherwise the ramp is modelled lane by lane."}
  road:
    type: object
    description: Road products (subsampling, spectra, ISO 8608 class, IRI, OpenCRG export).
    additionalProperties: false
    properties:
      source:
        enum: [auto, stereo, profilometer]
        default: auto
        description: Which measurement feeds a section's road products; auto takes the stereo images where a section has them, else the profilometer.
      sections:
        type: [array, "null"]
        items: {type: string}
        default: null
        description: Sections to process; null means every section with a road measurement.
      resolutions_mm:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [5, 10, 15]
        description: Coarser grid steps to subsample to (integer multiples of the measured step); each is its own job.
      subsample_method: {enum: [decimate, block_average], default: block_average, description: How coarser grids are made (docs/road.md).}
      block_min_valid_fraction: {type: number, minimum: 0, maximum: 1, default: 0.5, description: block_average leaves a hole where fewer cells are valid.}
      psd:
        type: object
        description: Along-track (Welch) and radially averaged 2-D PSDs, and the ISO 8608 fit.
        additionalProperties: false
        properties:
          segment_length_m: {type: [number, "null"], exclusiveMinimum: 0, default: 2.5, description: Welch segment length of the along-track PSD (null = whole profile).}
          window: {enum: [hann, boxcar], default: hann, description: Taper of each Welch segment and of the 2-D transform.}
          iso_band_cpm:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.011, 2.83]
            description: ISO 8608 fitting band in cycles/m, clipped to the frequencies the road resolves.
          radial_bins: {type: integer, minimum: 5, default: 60, description: Log-spaced bins of the radially averaged 2-D PSD.}
          radial_tile_length_m: {type: [number, "null"], exclusiveMinimum: 0, default: 10.0, description: Length of the along-track tiles whose 2-D spectra are averaged for the radial PSD (null = the whole grid in one transform; a 100 m road at 1 mm then needs several GB).}
      iri:
        type: object
        description: International Roughness Index (ASTM E1926 golden car) per lane.
        additionalProperties: false
        properties:
          speed_kmh: {type: number, exclusiveMinimum: 0, default: 80.0, description: Golden-car speed (ASTM E1926 uses 80).}
          max_gap_mm: {type: number, minimum: 0, default: 20, description: Longest hole filled by interpolation in a lane before IRI.}
      crg:
        type: object
        description: OpenCRG export.
        additionalProperties: false
        properties:
          fill_holes: {type: boolean, default: true, description: Fill holes before OpenCRG export (simulators do not all accept NaN).}

  vehicle:
    type: object
    description: "The vehicle stage (docs/vehicle.md): quarter car and trailer runs, Tables 2-5."
    additionalProperties: false
    properties:
      trailer:
        $ref: "#/$defs/trailer"
        description: >
          The model's trailer. The quarter car is one of its wheels: its sprung mass is the
          load on one suspension spring at rest, the unsprung mass, wheel, spring and damper
          are the trailer's.
      tyre:
        type: object
        default: {}
        description: Overrides of the model tyre's parameters (roadtex/vehicle/tyre.py, TyreParams); {} is the default LT245/75R16.
      simulation:
        type: object
        description: Time stepping and stability limits of every run.
        additionalProperties: false
        properties:
          output_rate_Hz: {type: number, exclusiveMinimum: 0, default: 2000, description: Rate of the recorded series (the thesis simulated and measured at 2 kHz).}
          max_travel_per_step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Largest wheel travel per physics step; faster runs take sub-steps (pybullet holds a force over its step).}
          min_substeps: {type: integer, minimum: 1, default: 1, description: Physics steps per output sample at least.}
          max_suspension_travel_m: {type: number, exclusiveMinimum: 0, default: 0.15, description: A suspension moving further from rest flags the run unstable and ends it.}
          max_tilt_deg: {type: number, exclusiveMinimum: 0, default: 30, description: Trailer roll or pitch beyond this flags the run unstable.}
          max_hitch_error_mm: {type: number, exclusiveMinimum: 0, default: 10, description: Hitch opening beyond this flags the run unstable.}
      quarter_car_run:
        type: object
        description: Where the quarter car drives.
        additionalProperties: false
        properties:
          section: {type: [string, "null"], default: qc_track, description: Road section driven over; null leaves the quarter car out (with Tables 2 and 3 and the speed study).}
          start_x_m: {type: number, default: 0.2, description: Wheel centre at the start, section x.}
          end_margin_m: {type: number, minimum: 0, default: 0.2, description: The run ends this far before the section end.}
          track_y_m: {type: [number, "null"], default: null, description: Lateral position of the wheel track; null is the middle of the road grid.}
      trailer_run:
        type: object
        description: Where the trailer is towed; its left wheel drives the section, the right one a level track beside it.
        additionalProperties: false
        properties:
          section: {type: [string, "null"], default: trailer_block, description: Road section under the left wheel; null leaves the trailer out (with Tables 4 and 5).}
          start_x_m: {type: number, default: -1.0, description: Axle at the start, section x; before 0 the wheel rolls on the level extension of the road's first row.}
          end_margin_m: {type: number, minimum: 0, default: 0.2, description: The run ends with the axle this far before the section end.}
          track_y_m: {type: [number, "null"], default: null, description: Lateral position of the left wheel's track; null is the middle of the road grid.}
          flat_reference_surfaces:
            type: array
            items: {type: string}
            minItems: 1
            default: [floor]
            description: The right wheel's level track lies at the median measured height of the section's segments with these surfaces.
          level: {type: boolean, default: true, description: "Level the road on those segments first: remove the slopes of a plane fitted to them (the block stands on a level floor; a measured road tilted by registration drift would make the trailer climb and roll)."}
      study:
        type: object
        description: The sweep (every point is its own job).
        additionalProperties: false
        properties:
          quarter_car_speeds_kmh:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 1
            default: [5, 10, 15, 60]
            description: Speeds of the speed study (first at the measured road, last against the coarsest); the road-resolution and tyre studies run at 5 km/h, which must be among them.
          trailer_speed_kmh: {type: number, exclusiveMinimum: 0, default: 5, description: Towing speed of the simulated trailer (the measured runs' speed).}
          tyre_resolution_roads_mm:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 1
            default: [1, 15]
            description: Roads of the tyre-resolution study (Table 2); each must be the native step or one of road.resolutions_mm.
      comparison:
        type: object
        description: How runs are compared (Eq. 22 of the thesis on distance-aligned signals; docs/vehicle.md).
        additionalProperties: false
        properties:
          step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Common distance grid the signals are resampled to.}
          exclude_start_m: {type: number, minimum: 0, default: 0.25, description: Settling distance left out at the start of the whole-run window.}
          exclude_end_m: {type: number, minimum: 0, default: 0.0, description: Distance left out at the end.}
          paving_surfaces:
            type: array
            items: {type: string}
            minItems: 1
            default: [granite_paving, granite_paving_replica]
            description: Segment surfaces that make the paving-only window.
          max_shift_mm: {type: number, exclusiveMinimum: 0, default: 100, description: Largest distance shift searched when aligning a measured log to a simulation by cross-correlation of Fz.}

  friction:
    type: object
    description: "The friction stage (docs/friction.md): scans, rubber, thermal camera, force-table experiments, estimates, Tables 6-9."
    additionalProperties: false
    properties:
      resolutions_mm:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [0.144, 0.168, 0.192, 0.216, 0.24]
        description: Steps each laser scan is resampled to (cubic spline) for the resolution study (Tables 7 and 9); the scan's own step is always kept. Each is its own job.
      scan:
        type: object
        description: Processing of each laser scan before its spectra (roadtex/friction/scan.py).
        additionalProperties: false
        properties:
          fill_max_gap_points: {type: integer, minimum: 1, default: 5, description: "Dropout runs up to this many points are bridged before windowing (0.6 mm at 0.12 mm: below the shortest wavelengths the estimate uses)."}
          resample_order: {type: integer, minimum: 1, maximum: 5, default: 3, description: Spline order of the resampling.}
      estimate:
        type: object
        description: The estimate along each scanned drag line (roadtex/friction/estimate.py, EstimateParams); the block footprint and drag line come from the manifest.
        additionalProperties: false
        properties:
          drag_step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Advance of the block between estimates (the thesis's 1 mm).}
          cut_fraction_of_rms: {type: [number, "null"], default: 0.5, description: "Top-topography cutting plane in rms above the mean (Sun et al. 2025, Materials 18, 3643); null: the whole levelled window."}
          area_correction: {enum: [divide, none], default: divide, description: Area-fraction correction of the top PSD.}
          psd_bins: {type: [integer, "null"], minimum: 2, default: null, description: Log-spaced radial PSD bins; null the default density.}
          psd_window: {enum: [hann, null], default: hann, description: Taper of each window's FFT.}
          min_valid_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: A window with fewer valid points gives no estimate (the PSD's hole budget).}
          lambda_min_steps: {type: number, exclusiveMinimum: 0, default: 2.0, description: Shortest Klueppel wavelength in scan steps (2, the Nyquist wavelength).}
          tg_C: {type: number, default: -40.0, description: "Glass transition of the model rubber for WLF. The thesis's 30 C puts every bench temperature below Tg, where WLF does not hold; -40 C is typical of SBR-based tread compounds."}
          poisson_ratio: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5, description: Rubber Poisson ratio.}
          n_omega: {type: integer, minimum: 3, default: 201, description: Klueppel frequency nodes.}
          n_projection: {type: integer, minimum: 4, default: 96, description: Gauss-Legendre nodes of the 2-D to 1-D PSD projection.}
          persson_gamma: {type: number, minimum: 0, maximum: 1, default: 1.0, description: "Persson's S = gamma + (1 - gamma) P^2 (1: the 2001 form)."}
          n_q: {type: integer, minimum: 3, default: 201, description: Persson wavenumber nodes.}
          n_phi: {type: integer, minimum: 2, default: 32, description: Persson angle nodes.}
      rubber:
        type: object
        description: The two rubber models fitted to the hysteresis test (roadtex/friction/rubber_fit.py).
        additionalProperties: false
        properties:
          E_glassy_Pa: {type: number, exclusiveMinimum: 0, default: 1.0e+10, description: "Glassy modulus E_m (thesis, after Persson: 10 GPa)."}
          E_rubbery_Pa: {type: number, exclusiveMinimum: 0, default: 1.0e+7, description: "Rubbery modulus E_e (thesis: 10 MPa)."}
          prony_decades: {type: number, exclusiveMinimum: 0, default: 6.0, description: "Starting span of the broad Prony series' relaxation times ((E_glassy / E_rubbery)^2 = 6 decades gives tan delta near 1); the span is fitted within prony_decades_bounds."}
          prony_decades_bounds:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [2.0, 14.0]
            description: "Range of the fitted span, decades (with the thesis's moduli tan delta about 20 to 0.35)."
          prony_branches_per_decade: {type: number, minimum: 1, default: 2.0, description: Maxwell branches per decade of the spectrum (two keep the ripple of tan delta small).}
          poisson_ratio: {type: number, minimum: 0, maximum: 0.5, default: 0.5, description: Rubber Poisson ratio in the sheared block of the hysteresis test.}
          reference_temperature_C: {type: number, default: 20.0, description: Temperature of the fitted master curve (the room of the hysteresis test).}
      temperature_source: {enum: [after, before, reference], default: after, description: "Rubber temperature of an estimate: the thermal frame after the run (the thesis's local surface temperature), before it, or the rubber's reference temperature (no WLF shift)."}
      experiment:
        type: object
        description: mu = Fx / Fz of the force-table logs on positions along the drag line (roadtex/friction/experiment.py).
        additionalProperties: false
        properties:
          min_fz_N: {type: number, exclusiveMinimum: 0, default: 15.0, description: mu is undefined where the normal force is below this (about ten times the load cells' noise).}
          position_step_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Position bins of mu along the drag line.}
      tables:
        type: object
        description: What Tables 6-9 compare (roadtex/friction/study.py, roadtex/tables/friction_tables.py).
        additionalProperties: false
        properties:
          estimator: {enum: [klueppel, persson], default: klueppel, description: Estimator of Tables 6-9 (the thesis's is Heinrich/Klueppel).}
          rubber_model: {enum: [zener, prony], default: zener, description: "Rubber of Tables 6-9: the thesis's Zener per speed or the broad Prony fit (both are in every estimate file)."}
          resolution_displacement_mm: {type: [number, "null"], default: null, description: "Displacement of the resolution tables (7 and 9); null: each surface's largest (the thesis's 3 mm)."}

  diagnosis:
    type: object
    description: "The diagnosis (docs/diagnosis.md, roadtex/diagnosis/): named causes as small model extensions fitted on training repeats and judged on held-out ones."
    additionalProperties: false
    properties:
      significance_z: {type: number, exclusiveMinimum: 0, default: 2.33, description: "A candidate passes when its mean held-out gain exceeds this many standard errors of the gain across held-out repeats (the repeats' spread is the noise floor). 2.33 is the one-sided 99 % point of a normal; with two held-out repeats the standard error has one degree of freedom and a round picks the best of several candidates, so this is a screening threshold whose false-claim rate the null trials measure (docs/diagnosis.md)."}
      min_gain_pct: {type: number, minimum: 0, default: 0.2, description: Smallest mean held-out gain worth a claim, percentage points of Eq. 22.}
      max_causes: {type: integer, minimum: 1, default: 4, description: Rounds of the greedy search (causes accepted at most).}
      macro:
        type: object
        description: "Measured trailer wheel forces against the trailer simulation (roadtex/diagnosis/macro.py)."
        additionalProperties: false
        properties:
          road_resolution_mm: {type: number, exclusiveMinimum: 0, default: 1, description: Road resolution of the baseline simulation (one of road.resolutions_mm or the native step).}
          tyre_resolution: {enum: [half, standard, double], default: standard, description: "Tyre of the baseline and every sensitivity run. The baseline is the study's own trailer run at that tyre, so it must be among vehicle.study's trailer runs (the default study simulates the trailer with the standard tyre only; another is refused with a message)."}
          training_repeats: {type: integer, minimum: 1, default: 2, description: "Repeats numbered up to this fit the candidates; the others (at least two) are held out."}
          channels:
            type: array
            items: {enum: [fx_N, fy_N, fz_N, mx_N_m, my_N_m, mz_N_m]}
            minItems: 1
            default: [fz_N, fx_N, fy_N, mx_N_m, my_N_m, mz_N_m]
            description: Channels of the measured wheel diagnosed (each on its own).
          profile_channel: {enum: [fx_N, fy_N, fz_N, mx_N_m, my_N_m, mz_N_m], default: fz_N, description: "The channel whose accepted geometry and tyre re-fit make the extended model (the one that sees heights)."}
          tyre_sensitivities:
            type: object
            additionalProperties: {type: number, exclusiveMinimum: 0, not: {const: 1}}
            default: {vertical_stiffness_N_per_m: 1.1, ring_damping_N_s_per_m: 1.5}
            description: "Tyre parameters of the baseline re-fit (mis-calibration) and the factor each sensitivity run scales it by (roadtex/vehicle/tyre.py names)."
          tyre_factor_range:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.5, 2.0]
            description: "A re-fitted tyre parameter outside this range of its model value is not a credible mis-calibration; the re-fit is then rejected (it still bars named causes only when it passes)."
          friction_surfaces:
            type: array
            items: {type: string}
            default: [ramp_plate]
            description: Surfaces that get a friction-change candidate (a sensitivity run with their mu at friction_probe_mu).
          friction_probe_mu: {type: number, exclusiveMinimum: 0, not: {const: 1}, default: 0.5, description: Friction of a surface in its sensitivity run (the model's is 1).}
          friction_mu_range:
            type: array
            items: {type: number, minimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.05, 2.0]
            description: A fitted friction coefficient outside this range is unphysical and its candidate rejected.
          crosstalk_sources:
            type: array
            items: {enum: [fx_N, fy_N, fz_N, mx_N_m, my_N_m, mz_N_m]}
            default: [fx_N, fy_N, fz_N]
            description: "Channels whose load may leak into another: each diagnosed channel gets a cross-talk candidate from each of these but itself."
          crosstalk_max: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.1, description: "A fitted leak above this fraction of the source channel is not a transducer's cross-talk (1-5 % is typical)."}
          gain_segment_ratio: {type: number, exclusiveMinimum: 1, default: 2.0, description: "A sensor gain's departure from 1 fitted inside each segment must lie within this factor of the global departure, on the same side (a transducer does not know the surface it is on)."}
          profile_surfaces:
            type: array
            items: {type: string}
            default: [ramp_plate]
            description: "Surfaces whose road the pipeline modelled rather than measured (the ramps): each of their segments gets a height-profile candidate."
          profile_terms: {type: integer, minimum: 1, default: 8, description: "Half-sine terms per segment (the shortest wavelength is twice the segment over this: 107 mm on the 427 mm ramps)."}
          profile_probe_mm: {type: number, exclusiveMinimum: 0, default: 1.0, description: Amplitude of each term in its sensitivity run.}
          profile_max_amplitude_mm: {type: number, exclusiveMinimum: 0, maximum: 50, default: 20.0, description: "A fitted term taller than this is not a hand-made ramp's waviness: the profile candidate is then rejected."}
          cross_slope_surfaces:
            type: array
            items: {type: string}
            default: [ramp_plate]
            description: "Surfaces whose segments get a cross-slope candidate (a modelled ramp leaning across: one slope per segment about the wheel's track): one sensitivity run per probe slope and segment (xs-<segment>-p<slope>, xs-<segment>-m<slope>). Empty: no cross-slope candidate."
          cross_slope_channel: {enum: [fx_N, fy_N, fz_N, mx_N_m, my_N_m, mz_N_m], default: mx_N_m, description: "The channel the cross slope is fitted on and the extended model takes it from (the one that sees roll: the height under the track does not change); diagnosed first (before profile_channel: a lean also moves the tread's edges up and down, which a profile fitted on Fz would take for waviness) and judged as fitted on the other channels. Must be one of channels for the candidate to run."}
          cross_slope_probes_mm_per_m:
            type: array
            items: {type: number, exclusiveMinimum: -200, exclusiveMaximum: 200, not: {const: 0}}
            uniqueItems: true
            minItems: 2
            default: [-60, -40, -20, -10, 10, 20, 40, 60]
            description: "Cross slopes of a segment's sensitivity runs, mm per m, of both signs: the response is interpolated between them and zero by a shape-preserving cubic (PCHIP, sample by sample; it is far from linear: on the test block the overturning moment per mm/m at 30 is half what it is at 10), and a fit at either end of the grid is rejected (the response beyond is unknown)."
          runout_orders:
            type: array
            items: {type: integer, minimum: 1, maximum: 8}
            uniqueItems: true
            default: [1, 2]
            description: "Wheel orders of the run-out candidate (the measured tyre out of round, against the logged wheel angle); two sensitivity runs each (ro-<k>-cos, ro-<k>-sin). Empty: no run-out candidate."
          runout_probe_mm: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 5, default: 0.5, description: "Amplitude of the run-out sensitivity runs."}
          runout_max_mm: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 5, default: 3.0, description: "A fitted run-out coefficient beyond this is not a tyre out of round: the candidate is then rejected."}
          runout_min_angle_spread_deg: {type: number, minimum: 0, maximum: 360, default: 30.0, description: "The training repeats' start angles must spread over at least this (2 arccos of their mean resultant; for two repeats, their difference), or a run-out is not told from a road feature and the candidate is rejected."}
          axle_mode_frequencies_Hz:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            anyOf: [{maxItems: 0}, {minItems: 3}]
            uniqueItems: true
            default: [6.0, 7.6, 9.5, 12.0, 15.1, 19.0, 24.0, 30.2, 38.0, 48.0]
            description: "Frequencies of the axle-mode candidate's grid (a structural mode: a modal mass on a spring to each hub); two sensitivity runs each (mode-<f>Hz-<m>kg). At least three, or empty: no axle-mode candidate."
          axle_mode_probe_masses_kg:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [4.0, 12.0]
            description: "The two modal masses each frequency is simulated with; the response at another mass is the parabola through zero and these. Each must be under the hub's own mass (unsprung_mass_kg - wheel_mass_kg)."
          axle_mode_damping_ratio: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05, description: "Damping of the axle mode, fraction of critical (not fitted: a lightly damped steel structure)."}
          axle_mode_max_mass_kg: {type: number, exclusiveMinimum: 0, default: 15.0, description: "A fitted modal mass at this limit (or at 0) is not credible: the candidate is then rejected."}
          enveloping_probe_factor:
            type: [number, "null"]
            exclusiveMinimum: 1
            default: 2.0
            description: "The enveloping candidate's sensitivity runs scale the belt's bending stiffness by this factor and by its inverse (env-up, env-down); null: no enveloping candidate."
          enveloping_factor_range:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.2, 5.0]
            description: "A fitted bending-stiffness factor at an end of this range is not a credible enveloping change (the candidate is then rejected); it must bracket 1."
      micro:
        type: object
        additionalProperties: false
        description: >
          The micro diagnosis (roadtex/diagnosis/micro.py): each drag run's mu against the
          estimate on the block's position, candidates fitted on the training speeds and judged
          on the others, each evaluated exactly from a table of estimates at shifted master
          curves. Skipped (with a message) when fewer than two drag runs are held out.
        default: {}
        properties:
          estimator: {enum: [klueppel, persson, null], default: persson, description: "Estimator diagnosed; null: friction.tables.estimator. Persson by default: with the thesis's Klueppel estimate and its Zener the estimate is 10-30 times the bench's and no cause can be told from the rubber's mis-calibration (docs/diagnosis.md)."}
          rubber_model: {enum: [zener, prony, null], default: prony, description: "Rubber model diagnosed; null: friction.tables.rubber_model."}
          training_speeds_m_min:
            type: [array, "null"]
            items: {type: number, exclusiveMinimum: 0}
            default: null
            description: "Speeds the candidates are fitted on (each a speed of the drag tests); null: every other speed from the slowest. The other speeds judge."
          start_region_mm: {type: number, exclusiveMinimum: 0, default: 40, description: "The start of each run (sliding distance) where the warm-up candidate's region errors are reported (about the thesis's first block)."}
          shift_range_decades:
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [-3.0, 3.0]
            description: "Shifts of the master curve the estimate is tabulated at (decades of frequency; must bracket 0). A candidate that asks for more on a case is not evaluated (its verdict says so: widen the range)."
          shift_step_decades: {type: number, exclusiveMinimum: 0, default: 0.25, description: "Step of the shift table (log-linear interpolation between steps)."}
          ratio_shift_step_decades: {type: number, exclusiveMinimum: 0, default: 0.5, description: "Step of the shifts the sub-resolution and pressure candidates' ratios to the estimate are computed at (a multiple of shift_step_decades; log-linear between, each shift computed when a candidate first needs it). The ratio depends on the shift (the continued texture weighs differently at each reduced speed), so it sets the extended estimate's temperature sensitivity; 0.5 decades interpolates the study's ratios within 4 % (largest log error over +-3 decades; 13-15 % at 1 decade)."}
          loss_scale_range:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.05, 20.0]
            description: "A baseline re-fit scaling the rubber's loss beyond this range is rejected as unphysical (the loop fixes the loss only at its own frequencies; a factor 20 is already a different compound)."
          master_shift_range_decades:
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [0.0, 0.0]
            description: "Shifts of the rubber's master curve in frequency the baseline re-fit searches (with the loss scale and slope), in steps of shift_step_decades; must include 0 and lie inside shift_range_decades. Off by default: near the bench's temperatures a shift of the whole curve is a uniform temperature offset, which would absorb any Tg error, and the level and slope already describe the curve locally."
          loss_slope_range:
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [-1.0, 1.0]
            description: "Changes of the loss modulus's log-log slope the baseline re-fit searches: the estimate times (v aT / v_ref)^n, v_ref the training runs' middle feed (the loop's 5-70 rad/s leave the slope at the texture's 10^3-10^5 rad/s uncertain: the Prony fit's breadth). Must include 0."
          loss_slope_step: {type: number, exclusiveMinimum: 0, default: 0.05, description: Grid step of the loss slope.}
          tg_range_C:
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [-70.0, -15.0]
            description: "Glass transitions searched by the flash-temperature candidate (tread compounds lie between about -70 and -20 C, ../shared/notes/friction.md); a fit at an edge is not identified or not a tread compound and is rejected."
          tg_step_K: {type: number, exclusiveMinimum: 0, default: 2.5, description: "Grid step of the Tg search (refined by a parabola)."}
          warmup_length_range_mm:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [2.0, 200.0]
            description: "Warm-up lengths searched (25 log-spaced values, refined by a parabola); a fit at an edge is rejected."
          adhesion:
            type: object
            additionalProperties: false
            default: {}
            description: "The adhesion candidate: a Gaussian over log10 of the reduced speed (Grosch 1963), amplitude in closed form at each peak of a grid."
            properties:
              peak_range_log10_m_s:
                type: array
                items: {type: number}
                minItems: 2
                maxItems: 2
                default: [-5.0, -1.0]
                description: "Peaks searched, log10 of the reduced speed in m/s."
              peak_step_decades: {type: number, exclusiveMinimum: 0, default: 0.25, description: Grid step of the peak.}
              width_decades: {type: number, exclusiveMinimum: 0, default: 1.5, description: "Width (standard deviation) of the Gaussian, decades (an estimate from Grosch's adhesion curves, which span about 3-4 decades)."}
              max_mu: {type: number, exclusiveMinimum: 0, default: 2.0, description: "A fitted amplitude above this (or below 0) is rejected as unphysical."}
          fine_texture:
            type: object
            additionalProperties: false
            default: {}
            description: "The sub-resolution candidate: each window's PSD continued as C ~ q^(-2(1+H)) from from_steps scan steps down to a fitted shortest wavelength (roadtex/friction/psd_extension.py)."
            properties:
              tail: {type: string, enum: [surface, window], default: surface, description: "Level and Hurst exponent of the continuation: the surface's (median log spectrum over its windows: texture below the resolution is the surface material's) or each window's own last nodes (their scatter is multiplied into the estimate)."}
              from_steps: {type: number, exclusiveMinimum: 0, default: 4.0, description: "Shortest wavelength the scan is trusted at, in scan steps (the 0.12 mm spot blurs the last octave)."}
              fit_decades: {type: number, exclusiveMinimum: 0, default: 0.5, description: Band below the trusted end the Hurst exponent is fitted on, decades of q.}
              lambda_min_range_mm:
                type: array
                items: {type: number, exclusiveMinimum: 0}
                minItems: 2
                maxItems: 2
                default: [0.005, 0.24]
                description: "Shortest wavelengths searched (log grid); a fit at an edge is rejected."
              n_grid: {type: integer, minimum: 3, default: 10, description: "Grid points (each one estimate per run)."}
          partial_contact:
            type: object
            additionalProperties: false
            default: {}
            description: "The partial-contact candidate: the block tilted on the force table by an edge drop (its trailing edge further from the surface than its leading edge, or the other way), the contact law of the face from the imprints (roadtex/friction/tilted_face.py); the estimate re-run at pressure factors for it."
            properties:
              edge_drop_range_mm:
                type: array
                items: {type: number, minimum: 0}
                minItems: 2
                maxItems: 2
                default: [0.0, 5.0]
                description: "Edge drops searched (refined by a parabola); a fit at an edge, the aligned block included, is not identified and is rejected."
              edge_drop_step_mm: {type: number, exclusiveMinimum: 0, default: 0.25, description: Grid step of the edge drop.}
              max_pressure_factor: {type: number, exclusiveMinimum: 1, default: 3.0, description: "Factor on the estimate's pressure (the aligned over the tilted contact) the table reaches at least (its last step may pass it); a fit needing more than the table holds is rejected."}
              pressure_step_decades: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Step of the pressure table in decades (log-linear between steps; each one estimate per run). The table starts one step below 1."}
              load_check_factor: {type: number, minimum: 1, default: 1.5, description: "A fitted edge drop is refused when it exceeds this factor times (plus load_check_slack_mm) the edge drop the measured loads imply: the load over the displacements follows the face's contact law (Winkler), and a tilt takes load at small displacements (the smallest over the surfaces with loads at two displacements or more; a rough surface's form takes contact like a tilt). The friction fits run 8-25 % high on the bench trials."}
              load_check_slack_mm: {type: number, minimum: 0, default: 0.5, description: "Slack of the load check, mm (the loads' own scatter and a flat block's slope)."}
              cop_check_factor: {type: number, minimum: 1, default: 1.5, description: "With the force table's origin in the campaign (drag runs' table_origin), a fitted edge drop is refused when it exceeds this factor times (plus cop_check_slack_mm) the size of the edge drop the runs' centres of pressure imply (their offset from the block centre against the face's Winkler pressure centre, TiltedFace.pressure_centre; the smallest over the surfaces). The centre of pressure also gives the tilt's sign."}
              cop_check_slack_mm: {type: number, minimum: 0, default: 0.25, description: "Slack of the centre-of-pressure check, mm (moment noise and offsets, the surface's own form under the block)."}

$defs:
  trailer:
    type: object
    additionalProperties: false
    required: [body_mass_kg, body_inertia_kg_m2, cg_ahead_of_axle_m, cg_height_m, hitch_ahead_of_axle_m, hitch_height_m, track_m, unsprung_mass_kg, wheel_mass_kg, wheel_spin_inertia_kg_m2, spring_N_per_m, damper_Ns_per_m]
    description: >
      A single-axle light test trailer (roadtex/vehicle/trailer.py). No data of the
      thesis's trailer survive; the defaults are estimates for such a trailer on
      LT245/75R16 wheels, stated with their reasoning.
    properties:
      body_mass_kg: {type: number, exclusiveMinimum: 0, default: 700, description: "Sprung mass: frame, body and instrumentation (estimate for a 1-1.5 t-rated single-axle trailer with a light load)."}
      body_inertia_kg_m2:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 3
        maxItems: 3
        default: [250, 600, 700]
        description: "Roll, pitch, yaw inertia about the centre of gravity (a uniform box of 700 kg, 3.2 x 1.8 x 0.8 m gives about 230, 630, 790 kg m2)."
      cg_ahead_of_axle_m: {type: number, minimum: 0, default: 0.25, description: "Centre of gravity ahead of the axle; with the hitch at 2.6 m it puts about 9 % of the weight on the hitch (the usual 7-10 % nose weight)."}
      cg_height_m: {type: number, exclusiveMinimum: 0, default: 0.6, description: Centre of gravity above the ground (estimate).}
      hitch_ahead_of_axle_m: {type: number, exclusiveMinimum: 0, default: 2.6, description: Hitch ball ahead of the axle (drawbar plus half the body, estimate).}
      hitch_height_m: {type: number, exclusiveMinimum: 0, default: 0.45, description: "Hitch ball above the ground (towing balls sit at 0.35-0.42 m by ISO 1103 / EU 94/20; a light truck's is higher)."}
      track_m: {type: number, exclusiveMinimum: 0, default: 1.6, description: Distance between the wheel centres (a light-truck axle, estimate).}
      unsprung_mass_kg: {type: number, exclusiveMinimum: 0, default: 50, description: "Per wheel: the wheel plus hub, brake drum and half the axle (estimate)."}
      wheel_mass_kg: {type: number, exclusiveMinimum: 0, default: 32, description: "Per wheel, the spinning part: an LT245/75R16 tyre of about 20 kg on a 7 x 16 in steel rim of about 12 kg."}
      wheel_spin_inertia_kg_m2: {type: number, exclusiveMinimum: 0, default: 1.6, description: "Spin inertia of that wheel: the tyre's mass mostly at 0.3-0.39 m gives about 1.3-1.9 kg m2."}
      spring_N_per_m: {type: number, exclusiveMinimum: 0, default: 60000, description: "Suspension rate at the wheel: a body bounce near 1.8 Hz with 330 kg on each spring, usual for a leaf-sprung trailer."}
      damper_Ns_per_m: {type: number, minimum: 0, default: 3000, description: "Damping at the wheel: about 0.34 of critical for the body bounce."}
  texture:
    type: object
    additionalProperties: false
    required: [rms_mm, hurst, rolloff_wavelength_mm, cutoff_wavelength_mm]
    properties:
      rms_mm: {type: number, minimum: 0, description: Root-mean-square height of the texture.}
      hurst: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: Hurst exponent.}
      rolloff_wavelength_mm: {type: number, exclusiveMinimum: 0, description: Longest wavelength of the self-affine range.}
      cutoff_wavelength_mm: {type: number, exclusiveMinimum: 0, description: Shortest wavelength in the texture.}

$schema: "https://json-schema.org/draft/2020-12/schema"
title: roadtex study configuration
description: >
  Every key of config/config.yaml. Lengths carry their unit in the key name
  (_m, _mm), frequencies in cycles per metre (_cpm), speeds in km/h (_kmh).
  Defaults are those of the full study.
type: object
additionalProperties: false
required: [seed, campaign, stereo, road]
properties:
  seed:
    type: integer
    minimum: 0
    default: 20240613
    description: Master seed of everything random (virtual site, instruments).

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

$defs:
  texture:
    type: object
    additionalProperties: false
    required: [rms_mm, hurst, rolloff_wavelength_mm, cutoff_wavelength_mm]
    properties:
      rms_mm: {type: number, minimum: 0, description: Root-mean-square height of the texture.}
      hurst: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: Hurst exponent.}
      rolloff_wavelength_mm: {type: number, exclusiveMinimum: 0, description: Longest wavelength of the self-affine range.}
      cutoff_wavelength_mm: {type: number, exclusiveMinimum: 0, description: Shortest wavelength in the texture.}

$schema: "https://json-schema.org/draft/2020-12/schema"
title: roadtex campaign manifest (campaign.yaml)
description: >
  Names every measurement file of a campaign, its instrument, units and
  metadata. Paths are relative to the folder holding campaign.yaml.
  See docs/campaign.md.
type: object
required: [schema_version, campaign, sections, measurements]
additionalProperties: false
properties:
  schema_version:
    description: Version of this manifest format.
    const: 1
  campaign:
    type: object
    required: [name]
    additionalProperties: false
    properties:
      name: {type: string, minLength: 1, description: Short name of the campaign.}
      description: {type: string}
      site: {type: string, description: Where the measurements were taken.}
      date: {type: string, description: Date of the campaign (ISO 8601).}
      generated_by:
        type: string
        description: Set by the virtual test site; absent for real measurements.
  sections:
    description: Measured stretches of road or blocks, by name.
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties:
      type: object
      required: [kind, length_m, width_m]
      additionalProperties: false
      properties:
        kind:
          description: What the section is.
          enum: [road, paving, paving_block_with_ramps, flat_concrete]
        surface: {type: string, description: Main surface material.}
        length_m: {type: number, exclusiveMinimum: 0}
        width_m: {type: number, exclusiveMinimum: 0}
        segments:
          description: Known stretches along the section (ramps, block, approach), in section x.
          type: array
          items:
            type: object
            required: [name, x_start_m, x_end_m, surface]
            additionalProperties: false
            properties:
              name: {type: string, minLength: 1}
              x_start_m: {type: number}
              x_end_m: {type: number}
              surface: {type: string, minLength: 1}
              rise_m:
                type: number
                description: >
                  Known height change over the segment (a ramp's rise, negative
                  going down), from a tape measure: the step between the mean
                  planes of the level segments either side. Segments without it
                  are taken as level. Lets the stereo stage bridge a ramp it
                  cannot see and tie what follows to that level
                  (stereo.registration.profile_tie).
              cross_slope_m_per_m:
                type: number
                minimum: -1
                maximum: 1
                description: >
                  Known lean across the segment (height gained per metre
                  towards +y), from a spirit level: a ramp the stereo stage
                  models gets this lean instead of the one its edges' lines
                  would give.
  measurements:
    type: array
    minItems: 1
    items:
      type: object
      required: [id, instrument, file, format, units]
      additionalProperties: false
      properties:
        id: {type: string, pattern: "^[A-Za-z0-9_.-]+$"}
        instrument:
          description: >
            profilometer: a road height map at regular steps (a road scanner,
            or any road a user already has as OpenCRG or roadtex NPZ).
            stereo_rig: grey-scale image pairs of a stereo rig, either of a
            calibration pattern (role calibration), of a flat reference plate
            (role flatness) or of a section of road (role road).
            wheel_force_transducer: a log of the six wheel-centre loads and
            the rotation angle of each instrumented wheel of a vehicle run
            at constant speed over a section.
            laser_scanner: a micro-texture height map of a strip of a
            section (the thesis's triangulation laser on a CNC).
            force_table: the six-component force-table log of one drag test
            of the tread block over a scanned strip.
            rubber_rig: the force-table log of one hysteresis test of the
            tread block (oscillated without sliding) at one speed.
            imprint_camera: a photograph of the paint imprint of the tread
            block at one vertical displacement, with a scale line.
            thermal_camera: raw frames of a thermal camera, either a
            calibration series against a reference camera (role
            calibration) or a frame of the tread block before or after a
            drag test (role run).
          enum: [profilometer, stereo_rig, wheel_force_transducer, laser_scanner, force_table, rubber_rig,
                 imprint_camera, thermal_camera]
        role:
          description: >
            What a stereo_rig measurement shows (calibration, flatness,
            road), or what a thermal_camera measurement is (calibration,
            run).
          enum: [calibration, flatness, road, run]
        section: {type: string}
        file:
          type: string
          minLength: 1
          description: >
            Path relative to the campaign folder. For image_pairs_csv, a CSV
            listing the pairs; for thermal_calibration_csv, a CSV listing the
            frames (docs/campaign.md).
        format:
          description: >
            opencrg (ASAM OpenCRG, any of KRBI/KDBI/LRFI/LDFI), roadtex_npz
            (docs/formats.md), image_pairs_csv (pair_id, left, right[, odometry_m]),
            wft_csv (time_s and seven channels per wheel, docs/formats.md),
            roadtex_scan_npz (micro-texture scan, roadtex/friction/scan.py),
            x3p (ISO 5436-2 micro-texture scan), force_table_csv (time_s,
            x_m and six force-table channels, roadtex/friction/force_table.py),
            hysteresis_csv (time_s, x_m, fx_N, fz_N, roadtex/friction/rubber.py),
            imprint_png (8-bit grey photograph), lepton_png (one raw 14-bit
            thermal frame as a 16-bit PNG, 80 x 60), thermal_calibration_csv
            (frame, time_s, reference_T_C).
          enum: [opencrg, roadtex_npz, image_pairs_csv, wft_csv, roadtex_scan_npz, x3p, force_table_csv,
                 hysteresis_csv, imprint_png, lepton_png, thermal_calibration_csv]
        units:
          type: object
          additionalProperties: false
          properties:
            length: {const: m, description: OpenCRG, roadtex NPZ and odometry carry metres.}
            height: {const: m}
            force: {const: N, description: Wheel-force-transducer forces.}
            moment: {const: N m, description: Wheel-force-transducer moments.}
            angle: {const: rad, description: Wheel rotation angle.}
            time: {const: s, description: Time stamps of a log.}
            temperature: {const: C, description: Temperatures in degrees Celsius (thermal camera).}
        dx_mm: {type: number, exclusiveMinimum: 0, description: Along-track sampling step.}
        dy_mm: {type: number, exclusiveMinimum: 0, description: Lateral sampling step.}
        metadata:
          type: object
          description: >
            Free instrument metadata (model, noise, operator...), and for
            stereo_rig the fields below; the fields of the other
            instruments are in their rules under allOf.
          properties:
            pattern:
              description: Calibration pattern of a role-calibration stereo measurement.
              type: object
              required: [type, rows, cols]
              properties:
                type: {enum: [asymmetric_circles, chessboard]}
                rows: {type: integer, minimum: 2}
                cols: {type: integer, minimum: 2}
                spacing_mm: {type: number, exclusiveMinimum: 0, description: Asymmetric circles, OpenCV layout ((2j + i mod 2) s, i s).}
                square_mm: {type: number, exclusiveMinimum: 0, description: Chessboard square size.}
            calibration: {type: string, description: "Id of the calibration measurement a role-road or role-flatness stereo measurement, or a role-run thermal_camera frame, uses."}
            flatness_um: {type: number, minimum: 0, description: "Certified flatness (peak to valley) of a role-flatness measurement's reference plate."}
            mount_height_m: {type: number, exclusiveMinimum: 0, description: Nominal height of the rig above the road.}
      allOf:
        - if: {properties: {instrument: {const: profilometer}}}
          then:
            required: [section]
            properties:
              units: {required: [length, height]}
              format: {enum: [opencrg, roadtex_npz]}
        - if: {properties: {instrument: {const: stereo_rig}}}
          then:
            required: [role]
            properties:
              format: {const: image_pairs_csv}
              role: {enum: [calibration, flatness, road]}
        - if: {required: [role], properties: {instrument: {const: stereo_rig}, role: {const: road}}}
          then:
            required: [section]
            properties: {metadata: {required: [calibration]}}
        - if: {required: [role], properties: {instrument: {const: stereo_rig}, role: {const: calibration}}}
          then:
            properties: {metadata: {required: [pattern]}}
            required: [metadata]
        - if: {properties: {instrument: {const: wheel_force_transducer}}}
          then:
            required: [section, metadata]
            properties:
              format: {const: wft_csv}
              units: {required: [force, moment, angle, time]}
              metadata:
                required: [vehicle, speed_kmh, sample_rate_Hz, wheels, wheel_on_section, x_start_m, repeat]
                properties:
                  vehicle:
                    description: What carried the transducers.
                    enum: [trailer, quarter_car]
                  speed_kmh: {type: number, exclusiveMinimum: 0, description: Constant speed of the run.}
                  sample_rate_Hz: {type: number, exclusiveMinimum: 0, description: Logging rate; checked against the file's time column.}
                  wheels:
                    description: Names of the instrumented wheels; the file has seven channels per wheel, prefixed with the name.
                    type: array
                    minItems: 1
                    uniqueItems: true
                    items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
                  wheel_on_section:
                    type: string
                    description: The wheel whose track crosses the section (one of wheels); the others roll beside it.
                  x_start_m: {type: number, description: Section x of the wheel centres at the first sample.}
                  repeat: {type: integer, minimum: 1, description: Number of this pass among repeated runs over the section (free-rolling and locked-wheel runs are numbered separately).}
                  brake: {enum: [free, locked], default: free, description: "How the wheels turned: free rolling (the default) or both locked by the brakes, sliding over the road (a locked-wheel skid run: the measured wheel's -Fx/Fz is the road's friction)."}
        - if: {properties: {instrument: {const: laser_scanner}}}
          then:
            required: [section, metadata, dx_mm, dy_mm]
            properties:
              format: {enum: [roadtex_scan_npz, x3p]}
              units: {required: [length, height]}
              metadata:
                required: [surface]
                properties:
                  surface:
                    description: Which friction surface the strip is (the drag tests name the scan).
                    enum: [concrete, paving]
                  spot_diameter_um: {type: number, minimum: 0, description: 1/e^2 intensity diameter of the laser spot.}
                  height_resolution_um: {type: number, minimum: 0, description: Height quantisation step of the scanner.}
                  target:
                    description: The scanned rectangle in the section's frame (first node and extent).
                    type: object
                    required: [x0_m, y0_m, length_m, width_m]
                    properties:
                      x0_m: {type: number, description: Section x of the first node.}
                      y0_m: {type: number, description: Section y of the first node.}
                      length_m: {type: number, exclusiveMinimum: 0, description: Extent along x.}
                      width_m: {type: number, exclusiveMinimum: 0, description: Extent along y.}
        - if: {properties: {instrument: {const: force_table}}}
          then:
            required: [section, metadata]
            properties:
              format: {const: force_table_csv}
              units: {required: [length, force, moment, time]}
              metadata:
                required: [surface, scan, displacement_mm, speed_m_min, repeat, sample_rate_Hz, block_length_mm,
                           block_width_mm, block_height_mm, drag_line]
                properties:
                  surface: {enum: [concrete, paving], description: The surface the block is dragged over.}
                  scan: {type: string, description: Id of the laser_scanner measurement of the strip the block is dragged along (same surface).}
                  displacement_mm: {type: number, exclusiveMinimum: 0, description: Vertical displacement the block is pressed onto the surface from its first touch.}
                  speed_m_min: {type: number, exclusiveMinimum: 0, description: CNC feed speed of the drag (m/min).}
                  repeat: {type: integer, minimum: 1, description: Number of this run among repeats at the same displacement and speed.}
                  sample_rate_Hz: {type: number, exclusiveMinimum: 0, description: Logging rate; checked against the file's time column.}
                  block_length_mm: {type: number, exclusiveMinimum: 0, description: Tread block length along the drag direction (x).}
                  block_width_mm: {type: number, exclusiveMinimum: 0, description: Tread block width across the drag.}
                  block_height_mm: {type: number, exclusiveMinimum: 0, description: Tread block height (uncompressed rubber thickness).}
                  drag_line:
                    description: Where the block's centre runs, in the section's frame.
                    type: object
                    required: [x_start_m, x_end_m, y_m]
                    properties:
                      x_start_m: {type: number, description: Section x of the block centre at the start of the drag.}
                      x_end_m: {type: number, description: Section x of the block centre at the end of the drag.}
                      y_m: {type: number, description: Section y of the drag line.}
                  ambient_C: {type: number, description: Room temperature during the test.}
                  dwell_s: {type: number, minimum: 0, description: Time the block is held pressed before the CNC moves.}
                  table_origin:
                    description: The force table's measuring origin (its moments are about it); with it the runs' centre of pressure is computed.
                    type: object
                    required: [x_m, y_m, depth_mm]
                    additionalProperties: false
                    properties:
                      x_m: {type: number, description: Section x of the origin.}
                      y_m: {type: number, description: Section y of the origin.}
                      depth_mm: {type: number, minimum: 0, description: How far the origin lies below the contact surface.}
                      yaw_deg: {type: number, exclusiveMinimum: -45, exclusiveMaximum: 45, description: Angle of the table's x axis from the drag line (default 0).}
        - if: {properties: {instrument: {const: rubber_rig}}}
          then:
            required: [metadata]
            properties:
              format: {const: hysteresis_csv}
              units: {required: [length, force, time]}
              metadata:
                required: [speed_m_min, sample_rate_Hz, amplitude_mm, compression_mm, block_length_mm, block_width_mm,
                           block_height_mm]
                properties:
                  speed_m_min: {type: number, exclusiveMinimum: 0, description: CNC feed speed of the oscillation (m/min).}
                  sample_rate_Hz: {type: number, exclusiveMinimum: 0, description: Logging rate.}
                  amplitude_mm: {type: number, exclusiveMinimum: 0, description: Tangential amplitude of the tool holder (+- this).}
                  compression_mm: {type: number, exclusiveMinimum: 0, description: Vertical compression of the block during the test.}
                  motion: {enum: [triangular, sinusoidal], description: "Shape of the motion: constant feed with instant reversals, or sinusoidal with the feed as peak speed."}
                  n_cycles: {type: integer, minimum: 1, description: Logged cycles.}
                  block_length_mm: {type: number, exclusiveMinimum: 0, description: Tread block length.}
                  block_width_mm: {type: number, exclusiveMinimum: 0, description: Tread block width.}
                  block_height_mm: {type: number, exclusiveMinimum: 0, description: Tread block height (uncompressed thickness).}
        - if: {properties: {instrument: {const: imprint_camera}}}
          then:
            required: [metadata]
            properties:
              format: {const: imprint_png}
              units: {required: [length]}
              metadata:
                required: [displacement_mm, scale_line_length_mm]
                properties:
                  displacement_mm: {type: number, exclusiveMinimum: 0, description: Vertical displacement the painted block was pressed onto the paper.}
                  scale_line_length_mm: {type: number, exclusiveMinimum: 0, description: True length of the scale line drawn in the photograph.}
                  block_length_mm: {type: number, exclusiveMinimum: 0, description: Tread block length.}
                  block_width_mm: {type: number, exclusiveMinimum: 0, description: Tread block width.}
        - if: {properties: {instrument: {const: thermal_camera}}}
          then:
            required: [role, metadata]
            properties:
              role: {enum: [calibration, run]}
        - if: {required: [role], properties: {instrument: {const: thermal_camera}, role: {const: calibration}}}
          then:
            properties:
              format: {const: thermal_calibration_csv}
              units: {required: [temperature, time]}
              metadata:
                required: [reference_accuracy_C, interval_s, region_px]
                properties:
                  reference_accuracy_C: {type: number, exclusiveMinimum: 0, description: Stated accuracy of the reference camera (+- this).}
                  reference_emissivity: {type: number, exclusiveMinimum: 0, maximum: 1, description: Emissivity set in the reference camera.}
                  interval_s: {type: number, exclusiveMinimum: 0, description: Nominal time between calibration images.}
                  ambient_C: {type: number, description: Room temperature of the session.}
                  region_px:
                    description: >
                      Pixels the reference temperatures are averaged over: within
                      radius of the centre (row and column counted from 0 at the
                      centre of the top-left pixel).
                    type: object
                    required: [centre_row, centre_col, radius]
                    properties:
                      centre_row: {type: number, description: Row of the region's centre.}
                      centre_col: {type: number, description: Column of the region's centre.}
                      radius: {type: number, exclusiveMinimum: 0, description: Radius of the region in pixels.}
        - if: {required: [role], properties: {instrument: {const: thermal_camera}, role: {const: run}}}
          then:
            properties:
              format: {const: lepton_png}
              metadata:
                required: [run, frame, calibration]
                properties:
                  run: {type: string, description: Id of the force_table measurement (drag run) the frame belongs to.}
                  frame: {enum: [before, after], description: Taken before the drag or after it.}
                  calibration: {type: string, description: Id of the role-calibration thermal_camera measurement of the same camera.}
                  delay_after_stop_s: {type: number, minimum: 0, description: Time from the CNC stopping to an after frame.}
                  block_region_px:
                    description: The tread block's pixels in the frame, a rectangle (row0, col0 at its top-left).
                    type: object
                    required: [row0, col0, rows, cols]
                    properties:
                      row0: {type: integer, minimum: 0, description: First row of the block.}
                      col0: {type: integer, minimum: 0, description: First column of the block.}
                      rows: {type: integer, minimum: 1, description: Rows of the block.}
                      cols: {type: integer, minimum: 1, description: Columns of the block.}

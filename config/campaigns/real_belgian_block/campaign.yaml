# A real road as a campaign: the measured Belgian block of the ASAM OpenCRG distribution
# (DaimlerChrysler, 2005; Apache-2.0), referred to by path, never copied into the project.
# The path is relative to this folder and expects the project's shared/ folder beside the
# clone (as on the development machines and in CI).
schema_version: 1
campaign:
  name: asam_belgian_block
  description: Measured Belgian block road from the ASAM OpenCRG demo data (10 mm grid)
  site: unknown test track (DaimlerChrysler measurement, 2005)
sections:
  belgian_block:
    kind: road
    surface: belgian_block
    length_m: 10.0
    width_m: 3.4
measurements:
  - id: crg_belgian_block
    instrument: profilometer
    section: belgian_block
    file: ../../../../shared/data/opencrg/belgian_block.crg
    format: opencrg
    units: {length: m, height: m}
    dx_mm: 10
    dy_mm: 10
    metadata:
      source: ASAM OpenCRG c-api/demo/bin/belgian_block.crg
      sha256: 52efddd93d188c68719f6f8e4fd048dfd5dc95b3003b7b72e5f0f29e10110aff

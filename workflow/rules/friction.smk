# Friction stage (docs/friction.md): laser scans to window spectra (one job per surface
# and scan resolution), the rubber, contact areas and thermal camera, the force-table
# experiments per surface, one estimate per surface, displacement, speed and resolution,
# Tables 6-9 and figures.

FRICTION = config["friction"]


def _friction_plan():
    """Surfaces, their scans, runs, displacements, speeds and native steps, and the bench files."""
    plan = {"surfaces": {}, "hysteresis": [], "imprints": [], "calibration": []}
    if GENERATED:
        from roadtex.site.instruments import micro_campaign as _mc

        if not _mc.enabled(SITE_CONFIG):
            return plan
        spec = _mc.MicroCampaignSpec.from_config(SITE_CONFIG)
        native = _fmt_mm(spec.scanner.step_m * 1e3)
        for s in _mc.drag_surfaces(spec):
            runs = spec.runs(s)
            plan["surfaces"][s] = {
                "scan": f"{CAMPAIGN_DIR}/{_mc.scan_file(s)}",
                "native": native,
                "logs": [f"{CAMPAIGN_DIR}/{_mc.force_log_file(r)}" for r in runs],
                "frames": [
                    f"{CAMPAIGN_DIR}/{_mc.frame_file(r, f)}"
                    for r in runs
                    for f in _mc.FRAMES
                ],
                "displacements": sorted(
                    {_fmt_mm(r.displacement_m * 1e3) for r in runs}, key=float
                ),
                "speeds": sorted({_fmt_mm(r.speed_m_min) for r in runs}, key=float),
                "pairs": {
                    (_fmt_mm(r.displacement_m * 1e3), _fmt_mm(r.speed_m_min))
                    for r in runs
                },
            }
        plan["hysteresis"] = [
            f"{CAMPAIGN_DIR}/{_mc.hysteresis_file(v)}" for v in spec.rig.speeds_m_min
        ]
        plan["imprints"] = [
            f"{CAMPAIGN_DIR}/{_mc.imprint_file(d)}"
            for d in spec.imprint_displacements_m
        ]
        plan["calibration"] = [f"{CAMPAIGN_DIR}/{_mc.CALIBRATION_CSV}"]
        return plan
    for s in sorted({m.metadata["surface"] for m in _CAMPAIGN.drag_runs()}):
        scans = _CAMPAIGN.micro_scans(s)
        if len(scans) != 1:
            raise WorkflowError(
                f"invalid campaign: {MANIFEST}: surface {s} has {len(scans)} laser scans; the friction stage needs one"
            )
        runs = _CAMPAIGN.drag_runs(s)
        plan["surfaces"][s] = {
            "scan": str(scans[0].path),
            "native": _fmt_mm(scans[0].dx_mm),
            "logs": [str(m.path) for m in runs],
            "frames": [
                str(f.path)
                for m in runs
                for f in _CAMPAIGN.thermal_frames(m.id).values()
            ],
            "displacements": sorted(
                {_fmt_mm(m.metadata["displacement_mm"]) for m in runs}, key=float
            ),
            "speeds": sorted(
                {_fmt_mm(m.metadata["speed_m_min"]) for m in runs}, key=float
            ),
            "pairs": {
                (
                    _fmt_mm(m.metadata["displacement_mm"]),
                    _fmt_mm(m.metadata["speed_m_min"]),
                )
                for m in runs
            },
        }
    plan["hysteresis"] = [str(m.path) for m in _CAMPAIGN.hysteresis_runs()]
    plan["imprints"] = [str(m.path) for m in _CAMPAIGN.imprints()]
    cal = _CAMPAIGN.thermal_calibration()
    plan["calibration"] = [str(cal.path)] if cal is not None else []
    return plan


FRICTION_PLAN = _friction_plan()
FRICTION_SURFACES = sorted(FRICTION_PLAN["surfaces"])


def _friction_check():
    if not FRICTION_SURFACES:
        return
    for s, p in FRICTION_PLAN["surfaces"].items():
        # Tables 6-9 need every displacement at every speed of a surface.
        missing = sorted(
            (d, v)
            for d in p["displacements"]
            for v in p["speeds"]
            if (d, v) not in p["pairs"]
        )
        if missing:
            raise WorkflowError(
                f"invalid campaign: {MANIFEST}: surface {s} has no drag run at (displacement mm, speed m/min) "
                f"{missing}; the friction tables need every displacement at every speed"
            )
    missing = [
        k for k in ("hysteresis", "imprints", "calibration") if not FRICTION_PLAN[k]
    ]
    if missing:
        raise WorkflowError(
            f"invalid campaign: {MANIFEST} has drag runs but no {', '.join(missing)} measurements; "
            "the friction estimate needs the rubber (hysteresis), the contact area (imprints) and "
            "the rubber temperature (thermal calibration)"
        )


_friction_check()


def friction_resolutions(surface):
    """Native scan step first, then every configured coarser resampling.

    Steps at or below the scan's own are dropped: upsampling adds no texture.
    """
    native = FRICTION_PLAN["surfaces"][surface]["native"]
    return [native] + [
        r
        for r in (_fmt_mm(x) for x in FRICTION["resolutions_mm"])
        if float(r) > float(native) * (1 + 1e-9)
    ]


def friction_estimates():
    """(surface, displacement, speed, resolution) of every estimate."""
    return [
        (s, d, v, r)
        for s in FRICTION_SURFACES
        for d in FRICTION_PLAN["surfaces"][s]["displacements"]
        for v in FRICTION_PLAN["surfaces"][s]["speeds"]
        for r in friction_resolutions(s)
    ]


def estimate_file(key, ext="parquet"):
    s, d, v, r = key
    return f"results/friction/estimate/{s}/d{d}mm_v{v}mpm_{r}mm.{ext}"


def friction_scan_file(wildcards):
    s = wildcards.surface
    if wildcards.res == FRICTION_PLAN["surfaces"][s]["native"]:
        return f"results/friction/scans/{s}/native.npz"
    return f"results/friction/scans/{s}/resampled_{wildcards.res}mm.npz"


FRICTION_TABLES = [
    t
    for s, names in (
        ("concrete", ["table6_concrete_displacement", "table7_concrete_resolution"]),
        ("paving", ["table8_paving_displacement", "table9_paving_resolution"]),
    )
    if s in FRICTION_SURFACES
    for t in names
]


def friction_figures():
    if not FRICTION_SURFACES:
        return []
    names = [
        "thermal_calibration",
        "temperature_rise",
        "rubber",
        "contact_area",
        "resolution",
    ]
    names += [f"traces_{s}" for s in FRICTION_SURFACES]
    return [f"results/figures/friction/{n}.png" for n in names]


def friction_targets():
    if not FRICTION_SURFACES:
        return []
    out = [
        f"results/tables/{t}.{ext}" for t in FRICTION_TABLES for ext in ("csv", "md")
    ]
    out += [
        f"results/tables/{t}.{ext}"
        for t in ("friction_models", "friction_conditions")
        for ext in ("csv", "md")
    ]
    return out + friction_figures()


wildcard_constraints:
    res=r"[0-9.]+",
    d=r"[0-9.]+",
    v=r"[0-9.]+",


rule friction_scan:
    input:
        manifest=MANIFEST,
        scan=lambda w: FRICTION_PLAN["surfaces"][w.surface]["scan"],
    output:
        scan="results/friction/scans/{surface}/native.npz",
        meta="results/friction/scans/{surface}/native.json",
    log:
        "results/logs/friction_scan/{surface}.log",
    benchmark:
        "results/benchmarks/friction_scan/{surface}.tsv"
    params:
        scan=FRICTION["scan"],
    script:
        "../../scripts/friction_scan.py"


rule friction_resample:
    input:
        scan="results/friction/scans/{surface}/native.npz",
    output:
        scan="results/friction/scans/{surface}/resampled_{res}mm.npz",
    log:
        "results/logs/friction_resample/{surface}_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_resample/{surface}_{res}mm.tsv"
    params:
        step_m=lambda w: float(w.res) * 1e-3,
        order=FRICTION["scan"]["resample_order"],
    script:
        "../../scripts/friction_resample.py"


rule friction_spectra:
    input:
        manifest=MANIFEST,
        scan=friction_scan_file,
    output:
        spectra="results/friction/spectra/{surface}/{res}mm.npz",
        psd="results/friction/spectra/{surface}/{res}mm_psd.csv",
    log:
        "results/logs/friction_spectra/{surface}_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_spectra/{surface}_{res}mm.tsv"
    params:
        estimate=FRICTION["estimate"],
    script:
        "../../scripts/friction_spectra.py"


rule friction_contact_area:
    input:
        manifest=MANIFEST,
        imprints=FRICTION_PLAN["imprints"],
    output:
        "results/friction/rubber/contact_area.csv",
    log:
        "results/logs/friction_contact_area.log",
    script:
        "../../scripts/friction_contact_area.py"


rule friction_rubber:
    input:
        manifest=MANIFEST,
        logs=FRICTION_PLAN["hysteresis"],
        areas="results/friction/rubber/contact_area.csv",
    output:
        damping="results/friction/rubber/damping.csv",
        rubber="results/friction/rubber/rubber.json",
    log:
        "results/logs/friction_rubber.log",
    params:
        rubber=FRICTION["rubber"],
    script:
        "../../scripts/friction_rubber.py"


rule friction_thermal_calibration:
    input:
        manifest=MANIFEST,
        series=FRICTION_PLAN["calibration"],
    output:
        fit="results/friction/thermal/calibration.json",
        points="results/friction/thermal/calibration_points.csv",
    log:
        "results/logs/friction_thermal_calibration.log",
    script:
        "../../scripts/friction_thermal_calibration.py"


rule friction_temperatures:
    input:
        manifest=MANIFEST,
        fit="results/friction/thermal/calibration.json",
        frames=[
            f
            for s in FRICTION_SURFACES
            for f in FRICTION_PLAN["surfaces"][s]["frames"]
        ],
    output:
        "results/friction/thermal/temperatures.csv",
    log:
        "results/logs/friction_temperatures.log",
    script:
        "../../scripts/friction_temperatures.py"


rule friction_experiment:
    input:
        manifest=MANIFEST,
        logs=lambda w: FRICTION_PLAN["surfaces"][w.surface]["logs"],
    output:
        runs="results/friction/experiment/{surface}/runs.csv",
        positions="results/friction/experiment/{surface}/positions.parquet",
        trend="results/friction/experiment/{surface}/trend.parquet",
    log:
        "results/logs/friction_experiment/{surface}.log",
    benchmark:
        "results/benchmarks/friction_experiment/{surface}.tsv"
    params:
        experiment=FRICTION["experiment"],
    script:
        "../../scripts/friction_experiment.py"


rule friction_estimate:
    input:
        spectra="results/friction/spectra/{surface}/{res}mm.npz",
        rubber="results/friction/rubber/rubber.json",
        areas="results/friction/rubber/contact_area.csv",
        runs="results/friction/experiment/{surface}/runs.csv",
        temperatures="results/friction/thermal/temperatures.csv",
    output:
        estimate="results/friction/estimate/{surface}/d{d}mm_v{v}mpm_{res}mm.parquet",
        meta="results/friction/estimate/{surface}/d{d}mm_v{v}mpm_{res}mm.json",
    log:
        "results/logs/friction_estimate/{surface}_d{d}mm_v{v}mpm_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_estimate/{surface}_d{d}mm_v{v}mpm_{res}mm.tsv"
    params:
        estimate=FRICTION["estimate"],
        rubber=FRICTION["rubber"],
        temperature_source=FRICTION["temperature_source"],
    script:
        "../../scripts/friction_estimate.py"


rule friction_tables:
    input:
        estimates=[
            estimate_file(k, e)
            for k in friction_estimates()
            for e in ("parquet", "json")
        ],
        positions=expand(
            "results/friction/experiment/{surface}/positions.parquet",
            surface=FRICTION_SURFACES,
        ),
        trends=expand(
            "results/friction/experiment/{surface}/trend.parquet",
            surface=FRICTION_SURFACES,
        ),
    output:
        [f"results/tables/{t}.{ext}" for t in FRICTION_TABLES for ext in ("csv", "md")],
        models_csv="results/tables/friction_models.csv",
        models_md="results/tables/friction_models.md",
        conditions_csv="results/tables/friction_conditions.csv",
        conditions_md="results/tables/friction_conditions.md",
    log:
        "results/logs/friction_tables.log",
    params:
        tables=FRICTION["tables"],
        surfaces=FRICTION_SURFACES,
        names=FRICTION_TABLES,
    script:
        "../../scripts/friction_tables.py"


rule plot_friction:
    input:
        points="results/friction/thermal/calibration_points.csv",
        fit="results/friction/thermal/calibration.json",
        temperatures="results/friction/thermal/temperatures.csv",
        damping="results/friction/rubber/damping.csv",
        rubber="results/friction/rubber/rubber.json",
        areas="results/friction/rubber/contact_area.csv",
        scans=expand(
            "results/friction/scans/{surface}/native.npz", surface=FRICTION_SURFACES
        ),
        positions=expand(
            "results/friction/experiment/{surface}/positions.parquet",
            surface=FRICTION_SURFACES,
        ),
        trends=expand(
            "results/friction/experiment/{surface}/trend.parquet",
            surface=FRICTION_SURFACES,
        ),
        estimates=[
            estimate_file(k, e)
            for k in friction_estimates()
            for e in ("parquet", "json")
        ],
        tables=[f"results/tables/{t}.csv" for t in FRICTION_TABLES],
    output:
        friction_figures(),
    log:
        "results/logs/plot_friction.log",
    params:
        surfaces=FRICTION_SURFACES,
        tables=FRICTION["tables"],
        estimate=FRICTION["estimate"],
    script:
        "../../scripts/plot_friction.py"

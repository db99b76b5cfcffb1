# Shared helpers: where the campaign is, which sections and resolutions to process.

import sys
from pathlib import Path

sys.path.insert(0, workflow.basedir)

from roadtex.campaign.manifest import load_campaign
from roadtex.errors import InputError

GENERATED = config["campaign"]["path"] is None
CAMPAIGN_DIR = "results/campaign" if GENERATED else config["campaign"]["path"]
MANIFEST = f"{CAMPAIGN_DIR}/campaign.yaml"


def _fmt_mm(value):
    """Resolution wildcard: millimetres without trailing zeros (1, 5, 0.5)."""
    return f"{float(value):g}"


SOURCE = config["road"]["source"]
STEREO_STEP = _fmt_mm(config["stereo"]["interpolation"]["step_mm"])


def _choose(section, has_profile, has_stereo):
    """Which measurement feeds a section's road products (config road.source)."""
    if SOURCE == "stereo" or (SOURCE == "auto" and has_stereo):
        if not has_stereo:
            raise WorkflowError(
                f"road.source is stereo but section {section} has no stereo images in {MANIFEST}"
            )
        return "stereo"
    if not has_profile:
        raise WorkflowError(
            f"road.source is {SOURCE} but section {section} has no profilometer measurement in {MANIFEST}"
        )
    return "profilometer"


if GENERATED:
    SITE_CONFIG = {**config["campaign"], "seed": config["seed"]}
    _PROF = list(config["campaign"]["profilometer"]["sections"])
    STEREO_SECTIONS = list(config["campaign"]["stereo_rig"]["sections"])
    _ROAD_SECTIONS = _PROF + [s for s in STEREO_SECTIONS if s not in _PROF]
    _SOURCE = {s: _choose(s, s in _PROF, s in STEREO_SECTIONS) for s in _ROAD_SECTIONS}
    _NATIVE = {
        s: (
            STEREO_STEP
            if _SOURCE[s] == "stereo"
            else _fmt_mm(config["campaign"]["profilometer"]["dx_mm"])
        )
        for s in _ROAD_SECTIONS
    }
    _ROAD_FILES = {s: f"{CAMPAIGN_DIR}/profilometer/{s}.crg" for s in _PROF}
    _STEREO_FILES = {s: f"{CAMPAIGN_DIR}/stereo/{s}/pairs.csv" for s in STEREO_SECTIONS}
    STEREO_CALIBRATION = (
        f"{CAMPAIGN_DIR}/stereo/calibration/pairs.csv" if STEREO_SECTIONS else None
    )
    STEREO_FLATNESS = (
        f"{CAMPAIGN_DIR}/stereo/flatness/pairs.csv"
        if STEREO_SECTIONS and config["campaign"]["stereo_rig"]["flatness"]["views"] > 0
        else None
    )
else:
    # A user's campaign exists before the run: validate it now so a bad manifest
    # fails before any job starts, naming the file and the field.
    try:
        _CAMPAIGN = load_campaign(CAMPAIGN_DIR)
    except InputError as exc:
        raise WorkflowError(f"invalid campaign: {exc}")
    _ROAD_SECTIONS = _CAMPAIGN.road_sections()
    _NATIVE, _ROAD_FILES, _STEREO_FILES, _SOURCE = {}, {}, {}, {}
    for _s in _ROAD_SECTIONS:
        _st = _CAMPAIGN.stereo_road(_s)
        _prof = _CAMPAIGN.by_instrument("profilometer", _s)
        _SOURCE[_s] = _choose(_s, bool(_prof), _st is not None)
        if _st is not None:
            _STEREO_FILES[_s] = str(_st.path)
        if _prof:
            _m = _CAMPAIGN.road_measurement(_s)
            if _m.dx_mm is None:
                raise WorkflowError(
                    f"invalid campaign: {MANIFEST}: measurement {_m.id}: dx_mm is required for road measurements"
                )
            _ROAD_FILES[_s] = str(_m.path)
        _NATIVE[_s] = (
            STEREO_STEP
            if _SOURCE[_s] == "stereo"
            else _fmt_mm(_CAMPAIGN.road_measurement(_s).dx_mm)
        )
    STEREO_SECTIONS = [s for s in _ROAD_SECTIONS if s in _STEREO_FILES]
    _cals = {_CAMPAIGN.stereo_road(s).metadata["calibration"] for s in STEREO_SECTIONS}
    if len(_cals) > 1:
        raise WorkflowError(
            f"invalid campaign: {MANIFEST}: stereo sections use several calibrations {sorted(_cals)}; one per campaign is supported"
        )
    STEREO_CALIBRATION = str(_CAMPAIGN.measurement(_cals.pop()).path) if _cals else None
    _flat = _CAMPAIGN.stereo_flatness() if STEREO_SECTIONS else None
    STEREO_FLATNESS = str(_flat.path) if _flat is not None else None

# The rig's disparity bias corrects the road clouds when the campaign has a flatness
# reference and the config asks for it (stereo.flatness.use).
USE_FLATNESS = STEREO_FLATNESS is not None and config["stereo"]["flatness"]["use"]

if config["road"]["sections"] is not None:
    _unknown = set(config["road"]["sections"]) - set(_ROAD_SECTIONS)
    if _unknown:
        raise WorkflowError(
            f"config road.sections names {sorted(_unknown)}, which have no road measurement "
            f"in {MANIFEST}; available: {_ROAD_SECTIONS}"
        )
    ROAD_SECTIONS = list(config["road"]["sections"])
else:
    ROAD_SECTIONS = _ROAD_SECTIONS


def native_res(section):
    return _NATIVE[section]


def road_resolutions(section):
    """Native resolution first, then every configured coarser one (duplicates of the native dropped)."""
    coarse = [_fmt_mm(r) for r in config["road"]["resolutions_mm"]]
    return [native_res(section)] + [r for r in coarse if r != native_res(section)]


def subsampled_resolutions():
    return sorted(
        {r for s in ROAD_SECTIONS for r in road_resolutions(s)[1:]}, key=float
    )


def road_source(section):
    return _SOURCE[section]


def road_file(wildcards):
    """The file a section's road grid is imported from: the profilometer scan or the stereo grid."""
    if _SOURCE[wildcards.section] == "stereo":
        return f"results/stereo/{wildcards.section}/grid.npz"
    return _ROAD_FILES[wildcards.section]


def stereo_pairs(wildcards):
    return _STEREO_FILES[wildcards.section]


def stereo_clouds_inputs(wildcards):
    out = {
        "manifest": MANIFEST,
        "pairs": stereo_pairs(wildcards),
        "calibration": "results/stereo/calibration.json",
    }
    if USE_FLATNESS:
        out["bias"] = "results/stereo/disparity_bias.json"
    return out


def campaign_root(relative):
    """The campaign folder of a generating rule whose first output is ``relative`` inside it, derived
    from the output (not hard-coded, so that storage plugins can rewrite the paths)."""
    return lambda w, output: str(output[0])[: -len(relative) - 1]


def wft_part(tag):
    """The generator's part of a trailer repeat: ``wft_<k>`` (free rolling, ``tag`` "") or
    ``wft_locked_<k>`` (``tag`` "_locked")."""
    return lambda w: f"wft{tag}_{w.repeat}"


def campaign_targets():
    """Every file of a generated campaign (a user's campaign exists already)."""
    if not GENERATED:
        return []
    from roadtex.site.generate import campaign_files

    return [f"{CAMPAIGN_DIR}/{f}" for f in campaign_files(SITE_CONFIG)]


def road_targets():
    out = []
    for s in ROAD_SECTIONS:
        for r in road_resolutions(s):
            out += [
                f"results/road/{s}/road_{r}mm.crg",
                f"results/road/{s}/metrics_{r}mm.json",
                f"results/figures/road_{s}_{r}mm.png",
            ]
    return out


def validation_targets():
    # Only a generated campaign has ground truth; a user's campaign is never validated.
    if not GENERATED:
        return []
    out = [
        f"results/validation/road_{s}.json"
        for s in ROAD_SECTIONS
        if _SOURCE[s] == "profilometer"
    ]
    if any(_SOURCE[s] == "stereo" for s in ROAD_SECTIONS):
        out += [
            "results/tables/measurement_accuracy.csv",
            "results/figures/measurement_accuracy.png",
        ]
    return out


def stereo_targets():
    return [
        f"results/stereo/{s}/report.json"
        for s in ROAD_SECTIONS
        if _SOURCE[s] == "stereo"
    ]


def _regex_alternatives(values):
    return "|".join(v.replace(".", r"\.") for v in sorted(set(values))) or "(?!)"


_NATIVE_SET = {native_res(s) for s in ROAD_SECTIONS}
_COARSE_SET = set(subsampled_resolutions())
if _NATIVE_SET & _COARSE_SET:
    raise WorkflowError(
        f"road resolutions {sorted(_NATIVE_SET & _COARSE_SET)} mm are measured for one section "
        "and subsampled for another; process those sections in separate runs"
    )


def native_grid(wildcards):
    return (
        f"results/road/{wildcards.section}/grid_{native_res(wildcards.section)}mm.npz"
    )


wildcard_constraints:
    section="[A-Za-z][A-Za-z0-9_]*",


# ----------------------------------------------------------------- vehicle stage

VEHICLE = config["vehicle"]
QC_SECTION = VEHICLE["quarter_car_run"]["section"]
TRAILER_SECTION = VEHICLE["trailer_run"]["section"]
# A vehicle whose section is null is not run (a campaign without such a road).
VEHICLE_SECTIONS = {
    v: s
    for v, s in (("quarter_car", QC_SECTION), ("trailer", TRAILER_SECTION))
    if s is not None
}
TYRE_RESOLUTIONS = ["half", "standard", "double"]

# Every trailer log (free-rolling and locked-wheel) by measurement id, and each one's brake.
if GENERATED:
    from roadtex.site.instruments import trailer_runs as _trailer_runs

    _WFT, _WFT_META = {}, {}
    for _b in _trailer_runs.BRAKES:
        for _k in _trailer_runs.repeats(SITE_CONFIG, _b):
            _entry = _trailer_runs.manifest_entry(SITE_CONFIG, _k, _b)
            _WFT[_entry["id"]] = (
                f"{CAMPAIGN_DIR}/{_trailer_runs.log_file(SITE_CONFIG, _k, _b)}"
            )
            _WFT_META[_entry["id"]] = _entry["metadata"]
else:
    _runs = [
        m
        for m in (
            _CAMPAIGN.wheel_force_runs(TRAILER_SECTION) if TRAILER_SECTION else []
        )
        if m.metadata["vehicle"] == "trailer"
    ]
    _WFT = {m.id: str(m.path) for m in _runs}
    _WFT_META = {m.id: m.metadata for m in _runs}
_BRAKE = {m: md.get("brake", "free") for m, md in _WFT_META.items()}
# Free-rolling runs are the thesis's (Table 4, the diagnosis's channels); locked-wheel runs
# only feed the diagnosis's skid channel.
WFT_RUNS = sorted(m for m in _WFT if _BRAKE[m] == "free") if TRAILER_SECTION else []
WFT_LOCKED_RUNS = (
    sorted(m for m in _WFT if _BRAKE[m] == "locked") if TRAILER_SECTION else []
)


def wft_file(wildcards):
    return _WFT[wildcards.measurement]


def _vehicle_check():
    for vehicle, section in VEHICLE_SECTIONS.items():
        if section not in ROAD_SECTIONS:
            raise WorkflowError(
                f"config vehicle.{vehicle}_run.section is {section}, which has no road in this study "
                f"(roads: {ROAD_SECTIONS}); set it to null to leave the {vehicle} out"
            )
    if not QC_SECTION:
        return
    speeds = VEHICLE["study"]["quarter_car_speeds_kmh"]
    if 5 not in speeds:
        raise WorkflowError(
            f"config vehicle.study.quarter_car_speeds_kmh {speeds} must hold 5 (Tables 2 and 3 run at 5 km/h)"
        )
    known = road_resolutions(QC_SECTION)
    bad = [
        r
        for r in VEHICLE["study"]["tyre_resolution_roads_mm"]
        if _fmt_mm(r) not in known
    ]
    if bad:
        raise WorkflowError(
            f"config vehicle.study.tyre_resolution_roads_mm {bad} are not road resolutions of {QC_SECTION} ({known} mm)"
        )


_vehicle_check()


def vehicle_runs():
    """Every simulation the vehicle tables use: (vehicle, road mm, speed km/h, tyre)."""
    runs = set()
    if QC_SECTION:
        qc_roads = road_resolutions(QC_SECTION)
        ref, coarsest = qc_roads[0], qc_roads[-1]
        for r in qc_roads:
            runs.add(("quarter_car", r, "5", "standard"))
        for r in VEHICLE["study"]["tyre_resolution_roads_mm"]:
            for t in TYRE_RESOLUTIONS:
                runs.add(("quarter_car", _fmt_mm(r), "5", t))
        for v in VEHICLE["study"]["quarter_car_speeds_kmh"]:
            for r in (ref, coarsest):
                runs.add(("quarter_car", r, _fmt_mm(v), "standard"))
    if TRAILER_SECTION:
        v = _fmt_mm(VEHICLE["study"]["trailer_speed_kmh"])
        for r in road_resolutions(TRAILER_SECTION):
            runs.add(("trailer", r, v, "standard"))
    return sorted(runs, key=lambda k: (k[0], float(k[1]), float(k[2]), k[3]))


def vehicle_run_dir(run):
    vehicle, res, speed, tyre = run
    return f"results/vehicle/{vehicle}/{res}mm_{speed}kmh_{tyre}"


def vehicle_run_files():
    return [
        f"{vehicle_run_dir(r)}/{f}"
        for r in vehicle_runs()
        for f in ("series.parquet", "run.json")
    ]


def measured_run_files(runs=None):
    """The processed series of the free-rolling trailer runs (or of ``runs``)."""
    return [
        f"results/vehicle/measured/{m}/{f}"
        for m in (WFT_RUNS if runs is None else runs)
        for f in ("series.parquet", "run.json")
    ]


VEHICLE_TABLES = (
    [
        "table2_tyre_resolution",
        "table3_quarter_car_road_resolution",
        "quarter_car_speed",
    ]
    if QC_SECTION
    else []
) + (
    ["table5_trailer_sim_vs_1mm_sim"]
    + (["table4_trailer_sim_vs_experiment"] if WFT_RUNS else [])
    if TRAILER_SECTION
    else []
)


def vehicle_targets():
    if not VEHICLE_SECTIONS:
        return []
    out = [
        f"results/tables/{t}.{ext}"
        for t in VEHICLE_TABLES
        for ext in ("csv", "md", "json")
    ]
    out += ["results/tables/vehicle_runs.csv", "results/tables/vehicle_runs.md"]
    return out + vehicle_figures()


def vehicle_figures():
    names = []
    if QC_SECTION:
        names += [
            "quarter_car_road_resolution",
            "quarter_car_tyre_resolution",
            "quarter_car_speed",
        ]
    if TRAILER_SECTION:
        names += ["trailer_road_resolution"] + (
            ["trailer_vs_measured"] if WFT_RUNS else []
        )
    return [f"results/figures/vehicle/{n}.png" for n in names]


def vehicle_roads(vehicle):
    section = VEHICLE_SECTIONS.get(vehicle)
    return road_resolutions(section) if section else []


# ----------------------------------------------------------------- friction stage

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
        f"results/tables/{t}.{ext}"
        for t in FRICTION_TABLES
        for ext in ("csv", "md", "json")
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


# ----------------------------------------------------------------- diagnosis stage

from roadtex.diagnosis.macro import (
    sensitivity_runs as _sensitivity_runs,
    skid_plan_problem as _skid_plan_problem,
    skid_runs as _skid_runs,
)

DIAGNOSIS = config["diagnosis"]
DIAG_MACRO = DIAGNOSIS["macro"]


def _trailer_segments():
    """Names and surfaces of the trailer section's segments (planning only)."""
    if GENERATED:
        from roadtex.site.sections import TrailerBlock

        return [{"name": n, "surface": s} for n, s in TrailerBlock.LAYOUT]
    return _CAMPAIGN.sections[TRAILER_SECTION]["segments"]


def _skid_plan():
    """None when the locked-wheel runs can be the diagnosis's skid channel, else why not
    (roadtex.diagnosis.macro.skid_plan_problem)."""
    return _skid_plan_problem(
        [_WFT_META[m]["repeat"] for m in WFT_LOCKED_RUNS],
        [_WFT_META[m]["speed_kmh"] for m in WFT_LOCKED_RUNS],
        DIAG_MACRO["training_repeats"],
        VEHICLE["study"]["trailer_speed_kmh"],
    )


def _macro_plan():
    """Whether the macro diagnosis runs and why not: it needs the trailer, its
    baseline simulation and training plus at least two held-out repeats."""
    if not TRAILER_SECTION or not WFT_RUNS:
        return None, "no measured trailer runs"
    need = DIAG_MACRO["training_repeats"] + 2
    if len(WFT_RUNS) < need:
        return None, (
            f"{len(WFT_RUNS)} measured trailer repeats; diagnosis.macro needs "
            f"training_repeats + 2 = {need}"
        )
    res = _fmt_mm(DIAG_MACRO["road_resolution_mm"])
    if res not in vehicle_roads("trailer"):
        raise WorkflowError(
            f"config diagnosis.macro.road_resolution_mm is {res}, not one of the trailer's "
            f"roads {vehicle_roads('trailer')}"
        )
    try:
        runs = _sensitivity_runs(DIAG_MACRO, _trailer_segments(), VEHICLE["trailer"])
    except ValueError as err:
        raise WorkflowError(f"config diagnosis.macro: {err}")
    speed = _fmt_mm(VEHICLE["study"]["trailer_speed_kmh"])
    if ("trailer", res, speed, DIAG_MACRO["tyre_resolution"]) not in vehicle_runs():
        raise WorkflowError(
            f"config diagnosis.macro: the study has no trailer run at {res} mm, {speed} km/h "
            f"with the {DIAG_MACRO['tyre_resolution']} tyre to diagnose (Table 4 uses the standard tyre)"
        )
    base = f"results/vehicle/trailer/{res}mm_{speed}kmh_{DIAG_MACRO['tyre_resolution']}"
    skid, why = {}, _skid_plan()
    if why is None:
        skid = {"baseline": {}, **_skid_runs(DIAG_MACRO, _trailer_segments())}
    elif WFT_LOCKED_RUNS:
        print(
            f"roadtex: the diagnosis's skid channel is skipped ({why})", file=sys.stderr
        )
    return {
        "res": res,
        "speed": speed,
        "baseline": base,
        "runs": runs,
        "skid": skid,
    }, ""


MACRO_PLAN, MACRO_SKIPPED = _macro_plan()
if MACRO_PLAN is None:
    print(f"roadtex: the macro diagnosis is skipped ({MACRO_SKIPPED})", file=sys.stderr)


def macro_sensitivity_files():
    return [
        f"results/diagnosis/macro/sensitivity/{r}/{f}"
        for r in MACRO_PLAN["runs"]
        for f in ("series.parquet", "run.json")
    ]


def skid_run_files():
    """The model's locked-wheel runs: the baseline and the skid channel's sensitivities (none
    without enough locked-wheel repeats)."""
    return [
        f"results/diagnosis/macro/skid/{r}/{f}"
        for r in MACRO_PLAN["skid"]
        for f in ("series.parquet", "run.json")
    ]


def model_run_extension(plan):
    """The extension of a model run ``{run}`` of the macro plan's ``plan`` ("runs": the
    sensitivities, "skid": the locked-wheel runs)."""
    return lambda w: MACRO_PLAN[plan][w.run]


DIAG_MICRO = DIAGNOSIS["micro"]


def _micro_plan():
    """Whether the micro diagnosis runs and why not: it needs drag tests with at least two
    held-out cases (speeds not among the training speeds)."""
    from roadtex.diagnosis.micro import training_speeds

    if not FRICTION_SURFACES:
        return None, "no drag tests"
    # The split is over the pooled speeds of every surface, as the diagnosis makes it.
    speeds = [float(v) for p in FRICTION_PLAN["surfaces"].values() for v in p["speeds"]]
    try:
        train = training_speeds(speeds, DIAG_MICRO["training_speeds_m_min"])
    except ValueError as err:
        raise WorkflowError(f"config {err}")
    held = sum(
        len(p["displacements"])
        for p in FRICTION_PLAN["surfaces"].values()
        for v in p["speeds"]
        if not any(abs(float(v) - t) <= 1e-9 * t for t in train)
    )
    if held < 2:
        return None, f"{held} held-out drag runs; diagnosis.micro needs at least 2"
    estimator = DIAG_MICRO["estimator"] or FRICTION["tables"]["estimator"]
    rubber = DIAG_MICRO["rubber_model"] or FRICTION["tables"]["rubber_model"]
    return {
        "estimator": estimator,
        "rubber_model": rubber,
        "tg_C": FRICTION["estimate"]["tg_C"],
        "reference_temperature_C": FRICTION["rubber"]["reference_temperature_C"],
    }, ""


MICRO_PLAN, MICRO_SKIPPED = _micro_plan()
if MICRO_PLAN is None:
    print(f"roadtex: the micro diagnosis is skipped ({MICRO_SKIPPED})", file=sys.stderr)


def native_estimate_files():
    """Every estimate at its scan's own resolution (parquet and JSON)."""
    return [
        estimate_file(k, e)
        for k in friction_estimates()
        if k[3] == FRICTION_PLAN["surfaces"][k[0]]["native"]
        for e in ("parquet", "json")
    ]


def micro_extended_files():
    """The micro diagnosis's extended estimates (Tables 6 and 8's extended columns), if it runs."""
    return [] if MICRO_PLAN is None else ["results/diagnosis/micro_extended.parquet"]


def diagnosis_targets():
    out = []
    if MACRO_PLAN is not None:
        out += [
            "results/diagnosis/macro.json",
            "results/tables/diagnosis_macro.csv",
            "results/tables/diagnosis_macro.md",
            "results/diagnosis/macro/extended/series.parquet",
            "results/figures/diagnosis/macro.png",
            "results/figures/diagnosis/macro_causes.png",
        ]
    if GENERATED and (MACRO_PLAN is not None or MICRO_PLAN is not None):
        out += ["results/tables/diagnosis_validation.csv"]
    if MICRO_PLAN is not None:
        out += [
            "results/diagnosis/micro.json",
            "results/diagnosis/micro_extended.parquet",
            "results/tables/diagnosis_micro.csv",
            "results/tables/diagnosis_micro.md",
            "results/figures/diagnosis/micro.png",
            "results/figures/diagnosis/micro_causes.png",
        ]
    return out


def extended_run_files():
    """The diagnosis's extended trailer run (Table 4's extended columns), if it runs."""
    if MACRO_PLAN is None:
        return []
    return [
        f"results/diagnosis/macro/extended/{f}" for f in ("series.parquet", "run.json")
    ]


# The claims scorecard's inputs (workflow/rules/claims.smk).
from roadtex.tables.claims import thesis_files

THESIS_TABLES_DIR = os.path.join(
    workflow.basedir, config["claims"]["thesis_tables_dir"]
)


def claims_tables():
    out = [f"results/tables/{t}.csv" for t in VEHICLE_TABLES + FRICTION_TABLES]
    if VEHICLE_TABLES:
        out.append("results/tables/vehicle_runs.csv")
    if FRICTION_TABLES:
        out += [
            "results/tables/friction_conditions.csv",
            "results/friction/thermal/temperatures.csv",
        ]
    return out


def for_report(paths, category):
    """Figures marked for the report, each with the caption named for its file (traces_<surface>
    share one); captions live in workflow/report/figures/."""
    out = []
    for p in paths:
        stem = Path(p).stem
        caption = "traces" if stem.startswith("traces_") else stem
        # (report( must not start a line here: the Snakefile parser would read the keyword)
        flagged = report(
            p, caption=f"../report/figures/{caption}.rst", category=category
        )
        out.append(flagged)
    return out


def _report_tables():
    """Every table the configured stages write: name -> its CSV, Markdown and (Tables 2-9) sidecar;
    and the report subcategory each is listed under."""
    groups = {"road_summary": "Roads"}
    if GENERATED and any(_SOURCE[s] == "stereo" for s in ROAD_SECTIONS):
        groups["measurement_accuracy"] = "Roads"
    groups.update({t: "Thesis tables" for t in VEHICLE_TABLES})
    if VEHICLE_TABLES:
        groups["vehicle_runs"] = "Vehicle"
    groups.update({t: "Thesis tables" for t in FRICTION_TABLES})
    if FRICTION_TABLES:
        groups.update(friction_models="Friction", friction_conditions="Friction")
    if MACRO_PLAN is not None:
        groups["diagnosis_macro"] = "Diagnosis"
    if MICRO_PLAN is not None:
        groups["diagnosis_micro"] = "Diagnosis"
    if GENERATED and (MACRO_PLAN is not None or MICRO_PLAN is not None):
        groups["diagnosis_validation"] = "Diagnosis"
    groups["claims"] = "Thesis tables"
    sidecars = set(VEHICLE_TABLES) | set(FRICTION_TABLES)
    tables = {
        name: {
            "csv": f"results/tables/{name}.csv",
            "md": f"results/tables/{name}.md",
            **({"sidecar": f"results/tables/{name}.json"} if name in sidecars else {}),
        }
        for name in groups
    }
    return tables, groups


REPORT_TABLES, REPORT_TABLE_GROUPS = _report_tables()


def report_targets():
    return [f"results/report/tables/{name}.html" for name in REPORT_TABLES]

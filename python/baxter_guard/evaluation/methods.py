"""The methods by name, the one list every command takes them from (`replay --method`, `evaluate
--methods`, `bench`, the closed-loop scenarios): what each is, and the configuration changes that
select it. The guard method is the default; "guard-…" rows switch one of its rules off (the
evaluation's ablations). The figures and the per-scene table show MAIN_METHODS."""

from __future__ import annotations

from ..config import GuardConfig, config_from_dict

METHODS: dict[str, tuple[str, dict[str, dict]]] = {
    "guard": (
        "the paper's stages measured point by point against the learned sphere model (default)",
        {"method": {"name": "guard"}},
    ),
    "paper-quantile": (
        "the paper's eq. 9-12 with eq. 10's raw radius the configured quantile (0.75)",
        {"method": {"name": "proposed"}},
    ),
    "paper": (
        "the paper's eq. 9-12 exactly, eq. 10's raw radius the max distance",
        {"method": {"name": "proposed"}, "sphere_model": {"radius_quantile": 1.0}},
    ),
    "previous": (
        "the paper's ref. [15]: a fixed-radius neighbourhood of the skeleton is robot",
        {"method": {"name": "previous"}},
    ),
    "previous-large": ("ref. [15] with the ROI radius doubled (the paper's Table 1)", {"method": {"name": "previous"}}),
    "guard-eq12-obstacles": (
        "guard, obstacles by superpixel mean to the axis (eq. 12)",
        {"method": {"name": "guard"}, "obstacles": {"surface_obstacles": False}},
    ),
    "guard-no-refine": (
        "guard, robot superpixels not refined against the envelopes",
        {"method": {"name": "guard"}, "self_identification": {"refine_robot": False}},
    ),
    "guard-eq11-object": (
        "guard, the object to operate by eq. 11 alone (no contact rule)",
        {"method": {"name": "guard"}, "obstacles": {"object_contact": False}},
    ),
    "guard-no-occlusion-prior": (
        "guard, unseen spheres keep radius 0",
        {"method": {"name": "guard"}, "sphere_model": {"occlusion_prior": False}},
    ),
    "guard-unseeded-spheres": (
        "guard, spheres filtered from radius 0 (eq. 10 as printed)",
        {"method": {"name": "guard"}, "sphere_model": {"seed_first_update": False}},
    ),
    "guard-cold-start": (
        "guard, the first frame's k-means capped at max_iterations like every other frame",
        {"method": {"name": "guard"}, "superpixels": {"seed_iterations": 10}},
    ),
    "guard-nearest-envelope": (
        "guard, robot points released by their nearest sphere's envelope alone",
        {"method": {"name": "guard"}, "self_identification": {"release_outside_union": False}},
    ),
    "guard-object-absorbed": (
        "guard, what a robot superpixel absorbs beyond the end-effector stays robot",
        {"method": {"name": "guard"}, "obstacles": {"object_beyond_tool": False}},
    ),
    "guard-uncarved": (
        "guard, spheres measured without free-space carving",
        {"method": {"name": "guard"}, "collision": {"carve_free_space": False}},
    ),
    "guard-unlearned-kept": (
        "guard, a sphere not learned yet keeps every point of its robot superpixels",
        {"method": {"name": "guard"}, "self_identification": {"release_unlearned": False}},
    ),
    "guard-model-envelope-bound": (
        "guard, a link's sphere not learned yet bounded by the whole model's largest envelope (the body's)",
        {"method": {"name": "guard"}, "self_identification": {"link_envelope_bound": False}},
    ),
    "guard-raw-depth": (
        "guard, obstacle points at their raw readings (no smoothing within the noise margin)",
        {"method": {"name": "guard"}, "collision": {"smooth_depth": False}},
    ),
    "guard-fixed-centres": (
        "guard, spheres centred on their skeleton points (centres not learned)",
        {"method": {"name": "guard"}, "sphere_model": {"learn_centres": False}},
    ),
    "guard-envelope-every-frame": (
        "guard, a learned sphere's envelope updated every frame, also while the sphere stands still",
        {"method": {"name": "guard"}, "sphere_model": {"envelope_motion_m": 0.0}},
    ),
    "guard-isotropic": (
        "guard, one radius per sphere (no direction bins)",
        {"method": {"name": "guard"}, "sphere_model": {"directional": False}},
    ),
    "guard-filtered-distance": (
        "guard, the filtered pair of eq. 13 alone is reported",
        {"method": {"name": "guard"}, "collision": {"conservative": False}},
    ),
}
MAIN_METHODS = ("guard", "paper-quantile", "paper", "previous", "previous-large")


def method_config(config: GuardConfig, method: str) -> GuardConfig:
    """`config` set to run `method` (one of METHODS)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {list(METHODS)}")
    data = config.model_dump()
    for section, values in METHODS[method][1].items():
        data[section].update(values)
    if method == "previous-large":
        data["roi"]["radius_m"] = 2 * config.roi.radius_m
    return config_from_dict(data, source=f"method '{method}'")

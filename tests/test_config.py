"""Typed configuration: the paper's defaults, TOML/YAML loading, and errors that name the key."""

from __future__ import annotations

import tomllib

import pytest

from baxter_guard.config import ConfigError, GuardConfig, config_from_dict, dump_config, load_config


def test_defaults_are_the_papers_values():
    c = GuardConfig()
    assert (c.camera.width, c.camera.height, c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy) == (
        640,
        480,
        525,
        525,
        319.5,
        239.5,
    )
    assert c.skeleton.spacing_m == 0.05
    assert c.roi.radius_m == 0.4
    assert c.superpixels.count == 30
    assert c.self_identification.robot_threshold_m == 0.12
    assert (c.sphere_model.filter_factor, c.sphere_model.min_points) == (0.9, 20)
    assert (c.obstacles.object_radius_m, c.obstacles.obstacle_radius_m) == (0.3, 0.3)
    assert c.collision.filter_factor == 0.7
    assert (c.avoidance.start_distance_m, c.avoidance.critical_distance_m, c.avoidance.max_speed) == (0.25, 0.08, 0.3)
    assert c.method.name == "guard"


def test_toml_and_yaml_load_the_same(tmp_path):
    (tmp_path / "g.toml").write_text("[roi]\nradius_m = 0.35\n[superpixels]\ncount = 40\n")
    (tmp_path / "g.yaml").write_text("roi:\n  radius_m: 0.35\nsuperpixels:\n  count: 40\n")
    a, b = load_config(tmp_path / "g.toml"), load_config(tmp_path / "g.yaml")
    assert a == b
    assert a.roi.radius_m == 0.35 and a.superpixels.count == 40
    assert a.collision.filter_factor == 0.7  # untouched keys keep their defaults


def test_dump_round_trips():
    c = config_from_dict({"method": {"name": "previous"}, "roi": {"radius_m": 0.8}})
    assert config_from_dict(tomllib.loads(dump_config(c))) == c


@pytest.mark.parametrize(
    "data, message",
    [
        ({"roi": {"radiu_m": 0.4}}, r"roi\.radiu_m: unknown key"),
        ({"rois": {}}, r"rois: unknown key"),
        ({"roi": {"radius_m": -0.1}}, r"roi\.radius_m: .*greater than 0 \(got -0\.1\)"),
        ({"sphere_model": {"filter_factor": 1.0}}, r"sphere_model\.filter_factor: .*less than 1"),
        ({"superpixels": {"count": 0}}, r"superpixels\.count"),
        ({"superpixels": {"count": "many"}}, r"superpixels\.count: .*integer.*'many'"),
        ({"method": {"name": "magic"}}, r"method\.name"),
        (
            {"avoidance": {"critical_distance_m": 0.3}},
            r"avoidance: critical_distance_m \(0\.3\) must be below start_distance_m",
        ),
        ({"camera": {"min_depth_m": 5.0}}, r"camera: min_depth_m"),
    ],
)
def test_bad_values_are_rejected_naming_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict(data)


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file '.*missing.toml'"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[roi\nradius_m = 1")
    with pytest.raises(ConfigError, match="bad.toml' is not valid TOML"):
        load_config(bad)
    unknown = tmp_path / "guard.ini"
    unknown.write_text("")
    with pytest.raises(ConfigError, match="unknown format '.ini'"):
        load_config(unknown)
    keyed = tmp_path / "keyed.yaml"
    keyed.write_text("roi:\n  radius_m: 0\n")
    with pytest.raises(ConfigError, match=r"config file '.*keyed.yaml': roi\.radius_m"):
        load_config(keyed)

"""The serve settings are stated once: the file's schema and the flags follow ServiceConfig."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from twinarm.cli._serve import config_of
from twinarm.cli.main import build_parser
from twinarm.service.config import (
    SETTING_BOUNDS,
    ConfigError,
    ServiceConfig,
    load_config_file,
)


def test_every_setting_is_a_flag_and_a_file_key(tmp_path: Path, capsys) -> None:
    names = [setting.name for setting in dataclasses.fields(ServiceConfig)]
    with pytest.raises(SystemExit):
        build_parser().parse_args(["serve", "--help"])
    help_text = capsys.readouterr().out
    for name in names:
        flag = name.replace("_", "-")
        assert f"--{flag}" in help_text or f"--no-{flag}" in help_text, name
    file = tmp_path / "twinarm.toml"
    file.write_text("workers = 1\nmax_pending = 3\nmax_payload = 4096\n")
    config = load_config_file(file)
    assert (config.workers, config.max_pending, config.max_payload) == (1, 3, 4096)


def test_the_readme_lists_every_flag() -> None:
    readme = (Path(__file__).parents[2] / "README.md").read_text(encoding="utf-8")
    for setting in dataclasses.fields(ServiceConfig):
        flag = setting.name.replace("_", "-")
        assert f"`--{flag}`" in readme or f"`--no-{flag}`" in readme, flag


@pytest.mark.parametrize(
    "name, bad, message",
    [
        ("workers", 257, "workers must be in [0, 256], got 257"),
        ("workers", -1, "workers must be in [0, 256], got -1"),
        ("max_pending", 0, "max_pending must be at least 1, got 0"),
        ("rotate_mb", 0.0, "rotate_mb must be in (0, 1000000], got 0.0"),
    ],
)
def test_the_file_the_flags_and_the_struct_share_the_bounds(
    name: str, bad: float, message: str, tmp_path: Path
) -> None:
    assert name in SETTING_BOUNDS
    with pytest.raises(ConfigError, match=name) as in_file:
        file = tmp_path / "twinarm.toml"
        file.write_text(f"{name} = {bad}\n")
        load_config_file(file)
    assert f"$.{name}" in str(in_file.value)
    flag = f"--{name.replace('_', '-')}"
    args = build_parser().parse_args(["serve", flag, str(bad)])
    with pytest.raises(ConfigError) as on_the_command_line:
        config_of(args).validated()
    assert str(on_the_command_line.value) == message
    with pytest.raises(ConfigError):
        ServiceConfig(**{name: bad}).validated()  # type: ignore[arg-type]  # out of bounds


def test_flags_override_the_file_and_sequences_repeat(tmp_path: Path) -> None:
    file = tmp_path / "twinarm.toml"
    file.write_text('namespace = "lab/a"\nworkers = 2\nlisten = ["tcp/127.0.0.1:1"]\n')
    args = build_parser().parse_args(
        [
            "serve",
            "-c",
            str(file),
            "-n",
            "lab/b",
            "-l",
            "tcp/127.0.0.1:2",
            "-l",
            "tcp/[::1]:3",
            "-e",
            "tcp/127.0.0.1:4",
        ]
    )
    config = config_of(args).validated()
    assert (config.namespace, config.workers, config.listen) == (
        "lab/b",
        2,
        ("tcp/127.0.0.1:2", "tcp/[::1]:3"),
    )
    assert config.connect == ("tcp/127.0.0.1:4",)
    assert config_of(build_parser().parse_args(["serve", "--no-log"])).log is False

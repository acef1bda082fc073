"""regard.errors: messages say what was wrong and where."""

from __future__ import annotations

import pytest

from regard.errors import DataFormatError, DependencyNotInstalled, RegardError


def test_data_format_error_names_file_line_and_column() -> None:
    error = DataFormatError("not a number: 'abc'", path="gaze.csv", line=7, column="yaw")
    assert str(error) == "gaze.csv, line 7, column 'yaw': not a number: 'abc'"
    assert (error.line, error.column) == (7, "yaw")
    assert isinstance(error, ValueError) and isinstance(error, RegardError)


def test_data_format_error_without_location_is_just_the_reason() -> None:
    assert str(DataFormatError("empty")) == "empty"


def test_dependency_not_installed_names_the_extra() -> None:
    error = DependencyNotInstalled("torch", "rl", "Training the DQN")
    assert "pip install 'regard[rl]'" in str(error)
    with pytest.raises(ImportError):
        raise error

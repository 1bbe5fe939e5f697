"""The environment variables are read one way (mrac_lesson.flags): any value but empty, 0, false, no, off is on."""

import pytest

from mrac_lesson import flags


@pytest.mark.parametrize("value", ["true", "1", "yes", "TRUE", "on", "github"])
def test_a_set_ci_variable_is_on_however_it_is_spelled(value):
    assert flags.in_ci({"CI": value})


@pytest.mark.parametrize("value", ["", "0", "false", "no", "off", " False "])
def test_an_empty_or_negative_ci_variable_is_off(value):
    assert not flags.in_ci({"CI": value})


def test_an_unset_variable_is_off():
    assert not flags.in_ci({}) and not flags.reading_copy({})
    assert flags.reading_copy({flags.READING_COPY: "1"})

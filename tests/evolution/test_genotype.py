"""Genotypes: validation, optics decoding (§3.2.1), JSON round trip and malformed files."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from controller import Network
from evolution.genotype import (GENOTYPE_FORMAT, Genotype, GenotypeError, decode_optics, genotype_from_json,
                                genotype_to_json, load_genotype, random_genotype, save_genotype)
from rig.interface import Optics, ToytownError

NET = "010100001000" * 3


def test_optics_fields_decode_to_the_papers_angles():
    o = decode_optics("0111" + "0011")
    assert o.acceptance == pytest.approx(8 * math.pi / 16)
    assert o.directions == pytest.approx((3 * math.pi / 15, -3 * math.pi / 15))
    assert decode_optics("0000" + "0000").acceptance == pytest.approx(math.pi / 16)
    assert decode_optics("1111" + "1111").acceptance == pytest.approx(math.pi)
    assert decode_optics("1111" + "1111").eccentricity == pytest.approx(math.pi)


def test_blind_genotypes_decode_to_no_eyes_and_a_network_without_eye_units():
    for optics in ("", "01010101"):
        net, o = Genotype(NET, optics, blind=True).decode()
        assert o == Optics.blind() and o.count == 0
        assert net.n_inputs == 6


def test_decode_gives_the_network_for_the_genotypes_eye_count():
    net, o = Genotype(NET, "10000111").decode()
    assert isinstance(net, Network) and net.n_eyes == o.count == 2
    assert net.n_links == 1


@pytest.mark.parametrize("kwargs, problem", [
    (dict(network=""), "empty"),
    (dict(network="0120"), "other than 0 and 1"),
    (dict(network=NET, optics="0101"), "8 bits"),
    (dict(network=NET, optics="0101010x"), "other than 0 and 1"),
    (dict(network=NET, optics=""), "8 bits"),
    (dict(network=NET, optics="01010101", blind="no"), "blind"),
])
def test_invalid_genotypes_are_refused(kwargs, problem):
    with pytest.raises(GenotypeError, match=problem):
        Genotype(**kwargs)


def test_genotype_errors_are_user_errors():
    assert issubclass(GenotypeError, ToytownError)


def test_json_round_trip_keeps_the_genotype_and_carries_a_format_tag(tmp_path):
    g = random_genotype(np.random.default_rng(1))
    text = genotype_to_json(g, info={"fitness": 1.5})
    d = json.loads(text)
    assert d["format"] == GENOTYPE_FORMAT == "toytown-genotype/1"
    assert d["info"] == {"fitness": 1.5}
    assert genotype_from_json(text) == g
    path = save_genotype(tmp_path / "best.json", g)
    assert load_genotype(path) == g
    assert [p.name for p in tmp_path.iterdir()] == ["best.json"]   # no temporary left behind


def test_random_genotypes_are_seeded_and_blind_ones_carry_no_optics():
    a = random_genotype(np.random.default_rng(2), genes=20)
    assert a == random_genotype(np.random.default_rng(2), genes=20)
    assert len(a.network) == 240 and len(a.optics) == 8 and not a.blind
    b = random_genotype(np.random.default_rng(2), blind=True)
    assert b.blind and b.optics == ""


def test_breeding_can_replace_chromosomes_through_dataclasses_replace():
    g = random_genotype(np.random.default_rng(3))
    h = dataclasses.replace(g, network=g.network + "1" * 12)
    assert h.optics == g.optics and len(h.network) == len(g.network) + 12


@pytest.mark.parametrize("content, problem", [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "JSON object"),
    ('{"format": "toytown-genotype/9", "network": "01", "optics": "", "blind": true}', "format must be"),
    ('{"network": "01", "optics": "", "blind": true}', "format must be"),
    ('{"format": "toytown-genotype/1", "network": "01a1", "optics": "01010101", "blind": false}', "other than 0 and 1"),
    ('{"format": "toytown-genotype/1", "network": "", "optics": "01010101", "blind": false}', "empty"),
    ('{"format": "toytown-genotype/1", "network": "0101", "optics": "010", "blind": false}', "8 bits"),
    ('{"format": "toytown-genotype/1", "network": "0101", "blind": false}', "missing key"),
    ('{"format": "toytown-genotype/1", "network": "0101", "optics": "", "blind": true, "x": 1}', "unknown key"),
    ('{"format": "toytown-genotype/1", "network": 101, "optics": "", "blind": true}', "string of 0/1"),
])
def test_malformed_files_raise_one_line_naming_the_file_and_problem(tmp_path, content, problem):
    path = tmp_path / "g.json"
    path.write_text(content)
    with pytest.raises(GenotypeError, match=problem) as e:
        load_genotype(path)
    message = str(e.value)
    assert str(path) in message and "\n" not in message


def test_missing_and_binary_files_raise_genotype_errors(tmp_path):
    with pytest.raises(GenotypeError, match="no such genotype file"):
        load_genotype(tmp_path / "absent.json")
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(GenotypeError, match="UTF-8"):
        load_genotype(tmp_path / "bin.json")


# ------------------------------------------------------------------ genetic receptor count (format 2)

def test_format_2_optics_decode_a_genetic_receptor_count_and_directions():
    import math as _m

    from evolution.genotype import GENETIC_OPTICS_BITS, decode_optics
    # i_alpha 7 (α = π/2), count field 2 → k = 3, directions fields 8, 7, 15 (then unused)
    bits = "0111" + "010" + "1000" + "0111" + "1111" + "0000" * 3
    assert len(bits) == GENETIC_OPTICS_BITS
    o = decode_optics(bits)
    assert o.count == 3 and o.acceptance == _m.pi / 2
    assert o.directions == (0.5 * _m.pi / 8, -0.5 * _m.pi / 8, 7.5 * _m.pi / 8)


def test_every_format_2_optics_string_decodes_to_one_to_six_receptors():
    from evolution.genotype import GENETIC_OPTICS_BITS, decode_optics
    rng = np.random.default_rng(3)
    counts = set()
    for _ in range(300):
        bits = "".join(rng.choice(["0", "1"], GENETIC_OPTICS_BITS))
        o = decode_optics(bits)
        assert 1 <= o.count <= 6 and all(abs(d) < np.pi for d in o.directions)
        counts.add(o.count)
    assert counts == {1, 2, 3, 4, 5, 6}


def test_format_2_genotypes_round_trip_through_json_with_their_own_tag():
    from evolution.genotype import genotype_from_json, genotype_to_json, random_genotype
    g = random_genotype(np.random.default_rng(4), genetic_receptors=True)
    text = genotype_to_json(g)
    assert '"toytown-genotype/2"' in text
    assert genotype_from_json(text) == g
    net, optics = g.decode()
    assert net.n_eyes == optics.count


def test_a_format_tag_that_does_not_match_the_optics_is_refused():
    from evolution.genotype import GenotypeError, genotype_from_json
    text = '{"format": "toytown-genotype/2", "network": "010101010101", "optics": "01010101", "blind": false}'
    with pytest.raises(GenotypeError, match="does not match"):
        genotype_from_json(text, "g.json")


# ------------------------------------------------------------------ receptor elevations (format 3)

def test_format_3_optics_decode_each_receptors_elevation():
    import math as _m

    from evolution.genotype import ELEVATION_OPTICS_BITS, decode_optics
    # as the format-2 example (3 receptors), then elevation fields 0, 8, 15 and three unused
    bits = "0111" + "010" + "1000" + "0111" + "1111" + "0000" * 3 + "0000" + "1000" + "1111" + "0101" * 3
    assert len(bits) == ELEVATION_OPTICS_BITS
    o = decode_optics(bits)
    assert o.count == 3 and o.directions == (0.5 * _m.pi / 8, -0.5 * _m.pi / 8, 7.5 * _m.pi / 8)
    assert o.elevations == (-8 * _m.pi / 64, 0.0, 7 * _m.pi / 64)


def test_every_format_3_optics_string_decodes_within_the_elevation_range():
    from evolution.genotype import ELEVATION_OPTICS_BITS, decode_optics
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(300):
        o = decode_optics("".join(rng.choice(["0", "1"], ELEVATION_OPTICS_BITS)))
        assert 1 <= o.count <= 6 and all(-np.pi / 8 - 1e-12 <= e <= 7 * np.pi / 64 + 1e-12 for e in o.elevations)
        seen.update(round(e / (np.pi / 64)) for e in o.elevations)
    assert seen == set(range(-8, 8))               # every field value is expressed


def test_with_elevations_keeps_the_robot_and_puts_its_elevations_under_genetic_control():
    from evolution.genotype import (ELEVATION_OPTICS_BITS, genotype_from_json, genotype_to_json, random_genotype,
                                    with_elevations)
    rng = np.random.default_rng(6)
    for _ in range(20):
        g = random_genotype(rng, genetic_receptors=True)
        e = with_elevations(g)
        assert len(e.optics) == ELEVATION_OPTICS_BITS and e.optics.startswith(g.optics)
        assert e.decode_optics() == g.decode_optics() and e.decode()[0] == g.decode()[0]
        text = genotype_to_json(e)
        assert '"toytown-genotype/3"' in text and genotype_from_json(text) == e
    paired = random_genotype(rng)
    assert with_elevations(paired) is paired                  # format 1 has no count to extend
    g3 = random_genotype(rng, genetic_receptors=True, receptor_elevation=True)
    assert len(g3.optics) == ELEVATION_OPTICS_BITS


def test_a_format_3_tag_on_format_2_optics_is_refused():
    from evolution.genotype import GENETIC_OPTICS_BITS, GenotypeError, genotype_from_json
    text = ('{"format": "toytown-genotype/3", "network": "010101010101", "optics": "'
            + "0" * GENETIC_OPTICS_BITS + '", "blind": false}')
    with pytest.raises(GenotypeError, match="does not match"):
        genotype_from_json(text, "g.json")


def test_format_4_optics_give_each_receptor_its_own_acceptance_and_with_acceptances_keeps_the_robot():
    import math as _m

    from evolution.genotype import (ELEVATION_OPTICS_BITS, FIELD_OPTICS_BITS, decode_optics, genotype_from_json,
                                    genotype_to_json, random_genotype, with_acceptances)
    f3 = "0111" + "001" + "1000" + "0111" + "0000" * 4 + "1000" * 6            # α π/2, 2 receptors, level
    bits = f3 + "0000" + "1111" + "0101" * 4
    assert len(bits) == FIELD_OPTICS_BITS
    o = decode_optics(bits)
    assert o.acceptances == (_m.pi / 16, _m.pi) and o.acceptance == _m.pi   # the shared field is not expressed
    rng = np.random.default_rng(7)
    for make in ({"genetic_receptors": True}, {"genetic_receptors": True, "receptor_elevation": True}):
        g = random_genotype(rng, **make)
        h = with_acceptances(g)
        assert len(h.optics) == FIELD_OPTICS_BITS and h.decode_optics() == g.decode_optics()
        text = genotype_to_json(h)
        assert '"toytown-genotype/4"' in text and genotype_from_json(text) == h
    assert len(random_genotype(rng, genetic_receptors=True, receptor_elevation=True,
                               receptor_acceptance=True).optics) == FIELD_OPTICS_BITS
    assert ELEVATION_OPTICS_BITS < FIELD_OPTICS_BITS

"""The network chromosome: every bit string decodes, genes map to links as documented,
and length changes change the network gradually."""

from __future__ import annotations

import json

import numpy as np
import pytest

from controller import GENE_BITS, MAX_HIDDEN, Network, decode_network, random_network_bits, read_genes
from rig.interface import TOUCH_SENSORS


def gene(kind: str, src: int, dst: int) -> str:
    return kind + format(src, "05b") + format(dst, "05b")


def named_links(net: Network) -> set[tuple[str, str, str]]:
    d = net.to_dict()
    names = {u["index"]: u["name"] for u in d["units"]}
    return {(names[link["src"]], names[link["dst"]], link["type"]) for link in d["links"]}


@pytest.mark.parametrize("n_eyes", [0, 2, 6])
def test_random_bit_strings_of_any_length_decode_to_valid_networks(n_eyes):
    rng = np.random.default_rng(n_eyes)
    lengths = [0, 1, 11, 12, 13, 23, 24, 2000] + rng.integers(0, 2001, 60).tolist()
    for length in lengths:
        bits = "".join(rng.choice(["0", "1"], length))
        net = decode_network(bits, n_eyes)
        assert net.n_inputs == 6 + n_eyes and net.n_outputs == 4
        assert net.n_units == net.n_inputs + 4 + net.n_hidden
        assert 0 <= net.n_hidden <= MAX_HIDDEN
        assert net.n_links <= length // GENE_BITS
        for s, d in ((net.normal_src, net.normal_dst), (net.veto_src, net.veto_dst)):
            assert s.size == 0 or (min(s.min(), d.min()) >= 0 and max(s.max(), d.max()) < net.n_units)
            assert len(set(zip(s.tolist(), d.tolist()))) == s.size
        # every hidden unit is named by some link
        used = set(np.concatenate([net.normal_src, net.normal_dst, net.veto_src, net.veto_dst]).tolist())
        assert set(range(net.n_inputs + 4, net.n_units)) <= used


def test_the_empty_chromosome_is_the_bare_network():
    net = decode_network("", 2)
    assert (net.n_units, net.n_hidden, net.n_links) == (12, 0, 0)


def test_genes_code_kind_source_and_target_as_documented():
    # address 8 = S3, 0 = front bumper, 6 = S1, 10 = eye 0, 16 = H0, 31 = H15
    bits = gene("01", 8, 8) + gene("11", 0, 6) + gene("10", 10, 16) + gene("00", 1, 7) + gene("01", 31, 9)
    net = decode_network(bits, 2)
    assert named_links(net) == {("S3", "S3", "normal"), ("front_bumper", "S1", "veto"),
                                ("eye0", "H0", "normal"), ("H15", "S4", "normal")}
    assert net.hidden_ids == (0, 15) and net.n_hidden == 2
    kind, src, dst = read_genes(bits)
    assert kind.tolist() == [1, 3, 2, 0, 1] and src.tolist() == [8, 0, 10, 1, 31]


def test_unit_numbering_puts_touch_then_eyes_then_outputs_then_hidden():
    net = decode_network(gene("01", 16, 6), 2)
    d = net.to_dict()
    assert [u["name"] for u in d["units"]] == list(TOUCH_SENSORS) + ["eye0", "eye1", "S1", "S2", "S3", "S4", "H0"]
    assert [u["role"] for u in d["units"]][5:9] == ["touch", "eye", "eye", "output"]
    outputs = [u for u in d["units"] if u["role"] == "output"]
    assert [(u["motor"], u["sign"]) for u in outputs] == [("left", 1), ("left", -1), ("right", 1), ("right", -1)]


def test_links_to_missing_eyes_are_dormant_until_the_eye_exists():
    bits = gene("01", 13, 6)   # eye 3 → S1
    assert decode_network(bits, 2).n_links == 0
    assert decode_network(bits, 0).n_links == 0
    assert named_links(decode_network(bits, 4)) == {("eye3", "S1", "normal")}


def test_repeated_genes_give_one_link_and_a_trailing_partial_gene_is_ignored():
    bits = gene("01", 2, 7) + gene("10", 2, 7)
    net = decode_network(bits, 2)
    assert net.n_links == 1
    assert decode_network(bits + "1" * 11, 2) == net


def test_adding_a_gene_adds_at_most_one_link_and_two_hidden_units_and_keeps_the_rest():
    rng = np.random.default_rng(7)
    for _ in range(200):
        bits = random_network_bits(rng, int(rng.integers(0, 40)))
        extra = random_network_bits(rng, 1)
        a, b = decode_network(bits, 2), decode_network(bits + extra, 2)
        la, lb = named_links(a), named_links(b)
        assert la <= lb and len(lb - la) <= 1
        assert set(a.hidden_ids) <= set(b.hidden_ids) and b.n_hidden - a.n_hidden <= 2


def test_array_and_string_chromosomes_decode_alike():
    rng = np.random.default_rng(8)
    bits = random_network_bits(rng, 25)
    arr = np.frombuffer(bits.encode(), dtype=np.uint8) - 48
    assert decode_network(arr, 2) == decode_network(bits, 2)
    assert decode_network(arr.astype(bool), 2) == decode_network(bits, 2)


@pytest.mark.parametrize("bad", ["0102", "01 1", "abc", np.array([0, 2, 1]), np.array([0.0, 1.0])])
def test_non_bit_chromosomes_are_refused(bad):
    with pytest.raises(ValueError):
        decode_network(bad, 2)


def test_more_eyes_than_format_one_addresses_are_refused():
    with pytest.raises(ValueError):
        decode_network("", 7)


def test_random_network_bits_are_seeded_and_whole_genes():
    a = random_network_bits(np.random.default_rng(1), 17)
    assert a == random_network_bits(np.random.default_rng(1), 17)
    assert len(a) == 17 * GENE_BITS and set(a) <= {"0", "1"}


def test_live_units_are_those_with_a_path_to_an_output():
    # bumper → H0 → S1 reaches a motor; eye0 → H1 is a dead end; H2 vetoes H0
    net = decode_network(gene("01", 0, 16) + gene("01", 16, 6) + gene("01", 10, 17) + gene("11", 18, 16), 2)
    names = [net.name(i) for i in np.flatnonzero(net.live_units())]
    assert names == ["front_bumper", "S1", "S2", "S3", "S4", "H0", "H2"]


def test_to_dict_is_json_and_lists_every_link_with_its_type():
    net = decode_network(random_network_bits(np.random.default_rng(9), 30), 2)
    d = json.loads(json.dumps(net.to_dict()))
    assert d["format"] == "toytown-network/1" and d["n_hidden"] == net.n_hidden
    assert len(d["units"]) == net.n_units and len(d["links"]) == net.n_links
    assert {link["type"] for link in d["links"]} <= {"normal", "veto"}

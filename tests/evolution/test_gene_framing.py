"""Gene-framed SAGA crossover keeps the reading frame: no link the parents lacked; the bit variant makes them."""

import numpy as np
import pytest

from controller.encoding import GENE_BITS, read_genes
from evolution.breeding import next_generation
from evolution.genotype import Genotype, genotype_from_json, genotype_to_json, random_genotype
from evolution.saga import gene_crossover, gene_tokens, saga_crossover


def links(bits: np.ndarray) -> set:
    """Expressed-or-dormant links of a chromosome: (veto?, source, target) of every non-silent gene."""
    kind, src, dst = read_genes(bits)
    return {(int(k) == 3, int(s), int(d)) for k, s, d in zip(kind, src, dst) if k != 0}


def distinct_gene_parent(rng, n: int) -> np.ndarray:
    """A chromosome of n distinct non-silent genes whose links are distinct too."""
    pool = rng.permutation(3 * 32 * 32)[:n]  # (kind 1..3) × source × target, drawn without repeats
    kind, rest = pool // 1024 + 1, pool % 1024
    genes = (kind << 10) | rest
    if rng.random() < 0.5:  # the two normal kinds are one link: use 01 or 10 at random
        genes = np.where(kind == 1, (2 << 10) | rest, genes)
    out = ((genes[:, None] >> np.arange(GENE_BITS - 1, -1, -1)) & 1).astype(np.uint8)
    return out.reshape(-1)


def new_link_rate(cross, pairs: int = 300, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    made = 0
    for _ in range(pairs):
        a = distinct_gene_parent(rng, int(rng.integers(10, 40)))
        b = distinct_gene_parent(rng, int(rng.integers(10, 40)))
        child = cross(a, b, rng)
        made += bool(links(child) - links(a) - links(b))
    return made / pairs


def test_gene_crossover_never_makes_a_link_found_in_neither_parent_while_bit_crossover_often_does():
    assert new_link_rate(gene_crossover) == 0.0
    assert new_link_rate(saga_crossover) > 0.5   # the frame-shifting variant, for comparison


def test_gene_crossover_cuts_at_gene_boundaries_and_keeps_whole_genes_of_each_parent():
    rng = np.random.default_rng(3)
    for _ in range(100):
        a = distinct_gene_parent(rng, int(rng.integers(1, 30)))
        b = distinct_gene_parent(rng, int(rng.integers(1, 30)))
        child = gene_crossover(a, b, rng)
        assert len(child) % GENE_BITS == 0
        ga, gb, gc = (list(gene_tokens(x)) for x in (a, b, child))
        cuts = [k for k in range(len(gc) + 1) if gc[:k] == ga[:k] and gc[k:] == gb[len(gb) - (len(gc) - k):]]
        assert cuts, "the child is not a prefix of a's genes joined to a suffix of b's"


def test_gene_crossover_of_identical_parents_returns_that_parent_and_keeps_a_trailing_partial_gene():
    rng = np.random.default_rng(4)
    for n in (0, 12, 13, 120, 365):
        a = rng.integers(0, 2, n).astype(np.uint8)
        for _ in range(5):
            assert np.array_equal(gene_crossover(a, a.copy(), rng), a)


@pytest.mark.parametrize("genes", [1, 5, 30])
def test_inserting_or_deleting_one_gene_at_any_gene_boundary_changes_at_most_one_link(genes):
    rng = np.random.default_rng(genes)
    for _ in range(20):
        a = rng.integers(0, 2, genes * GENE_BITS).astype(np.uint8)
        base = links(a)
        for k in range(genes + 1):
            new = rng.integers(0, 2, GENE_BITS).astype(np.uint8)
            ins = np.concatenate([a[: k * GENE_BITS], new, a[k * GENE_BITS:]])
            assert len(links(ins) ^ base) <= 1
        for k in range(genes):
            dele = np.concatenate([a[: k * GENE_BITS], a[(k + 1) * GENE_BITS:]])
            assert len(links(dele) ^ base) <= 1


def test_a_gene_inserted_inside_a_gene_can_change_several_links_which_is_why_cuts_keep_the_frame():
    rng = np.random.default_rng(7)
    worst = 0
    for _ in range(200):
        a = rng.integers(0, 2, 10 * GENE_BITS).astype(np.uint8)
        at = 5 * GENE_BITS + int(rng.integers(1, GENE_BITS))
        ins = np.concatenate([a[:at], rng.integers(0, 2, GENE_BITS).astype(np.uint8), a[at:]])
        worst = max(worst, len(links(ins) ^ links(a)))
    assert worst >= 2


def test_children_record_the_framing_that_bred_them_and_gene_framed_lengths_stay_whole_genes():
    rng = np.random.default_rng(5)
    pop = [random_genotype(rng) for _ in range(10)]
    for framing in ("gene", "bit"):
        kids = pop
        for _ in range(5):
            kids = next_generation(kids, rng.random(len(kids)), rng, framing=framing)
        assert {k.framing for k in kids} == {framing}
        if framing == "gene":
            assert all(len(k.network) % GENE_BITS == 0 for k in kids)
    with pytest.raises(ValueError, match="framing"):
        next_generation(pop, rng.random(10), rng, framing="byte")


def test_the_genotype_file_records_its_framing_and_a_file_without_one_loads_as_bit():
    g = Genotype("0" * 24, "01010101", framing="bit")
    assert genotype_from_json(genotype_to_json(g)).framing == "bit"
    assert genotype_from_json(genotype_to_json(Genotype("0" * 24, "01010101"))).framing == "gene"
    old = '{"format": "toytown-genotype/1", "network": "010101010101", "optics": "00000000", "blind": false}'
    assert genotype_from_json(old).framing == "bit"
    with pytest.raises(ValueError, match="framing"):
        genotype_from_json(old.replace("}", ', "framing": "codon"}'))

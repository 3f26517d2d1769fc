"""The paper's network controller: noisy linear threshold units, normal and veto links.

``decode_network`` turns a network chromosome into a ``Network``; ``NetworkBatch`` steps
a whole population's networks together; ``NetworkParams`` holds the unit constants.
"""

from controller.batch import BACKENDS, NetworkBatch, motor_signals
from controller.encoding import (GENE_BITS, MAX_EYES, MAX_HIDDEN, Network, decode_network, random_network_bits,
                                 read_genes)
from controller.units import NetworkParams, noise_table, transfer

__all__ = [
    "BACKENDS", "GENE_BITS", "MAX_EYES", "MAX_HIDDEN", "Network", "NetworkBatch", "NetworkParams",
    "decode_network", "motor_signals", "noise_table", "random_network_bits", "read_genes", "transfer",
]

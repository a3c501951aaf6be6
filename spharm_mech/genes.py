"""Gene names in field tags: aliases and tag parsing (no heavy imports: the Snakefile uses it).

BDTNP and the original's files tag gene fields ``<name>__<cohort>`` (e.g. ``sna__6``) and
call dl ``dorsal``; these helpers let a configuration name a gene either way.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

#: Alternative names of genes in field tags (lower case).
GENE_ALIASES: dict[str, tuple[str, ...]] = {
    "dl": ("dl", "dorsal"),
    "sna": ("sna", "snail"),
    "twi": ("twi", "twist"),
    "hkb": ("hkb", "huckebein"),
    "dfd": ("dfd", "deformed"),
    "eve": ("eve", "even-skipped"),
    "ftz": ("ftz", "fushi-tarazu"),
}


def base_name(tag: str) -> str:
    """Field tag → lower-case gene name: ``'sna__6' → 'sna'``, ``'hbP__6]' → 'hbp'``."""
    return re.sub(r"__\d+$", "", tag.strip().rstrip("]")).lower()


def gene_names(gene: str) -> set[str]:
    """Lower-case names ``gene`` may appear under: itself and its aliases (either way round)."""
    wanted = {gene.lower(), *GENE_ALIASES.get(gene.lower(), ())}
    for aliases in GENE_ALIASES.values():  # an alias given for a canonical name
        if gene.lower() in aliases:
            wanted.update(aliases)
    return wanted


def matching_fields(gene: str, fields: Iterable[str]) -> list[str]:
    """The field tags among ``fields`` whose gene part is ``gene`` or one of its aliases."""
    wanted = gene_names(gene)
    return [f for f in fields if base_name(f) in wanted]

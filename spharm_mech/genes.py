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


def find_field(gene: str, fields: Iterable[str], source: str = "") -> str:
    """The one field tag among ``fields`` that holds ``gene``: the rule of every command.

    An exact tag wins; otherwise the tag's gene part (cohort suffix ``__N`` dropped,
    case ignored) is matched against ``gene`` and its aliases (:data:`GENE_ALIASES`),
    so ``sna`` finds ``sna__6`` and ``dl`` finds ``dorsal``.

    Parameters
    ----------
    gene : str
        Name as given by the user or a configuration.
    fields : iterable of str
        Field tags of a shape or columns of a gene table.
    source : str
        File named in the error message.

    Raises
    ------
    InputError
        No field, or more than one, matches; the message lists the fields.
    """
    from spharm_mech.errors import InputError

    fields = list(fields)
    if gene in fields:
        return gene
    matches = matching_fields(gene, fields)
    if len(matches) == 1:
        return matches[0]
    where = f"{source}: " if source else ""
    if not matches:
        shown = ", ".join(fields[:30]) + (" ..." if len(fields) > 30 else "") or "(none)"
        raise InputError(f"{where}no field {gene!r} (or an alias of it); fields: {shown}")
    raise InputError(f"{where}gene {gene!r} is ambiguous: matches {matches}; name one exactly")

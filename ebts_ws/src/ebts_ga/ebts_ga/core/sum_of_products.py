"""A minimised sum of products of a Boolean function given by its true rows and don't-cares.

The Quine-McCluskey method with the prime-implicant chart reduction of
sympy 1.14's ``SOPform``, step for step, and its expression written as sympy
prints it: the same prime implicants chosen and the same text, without
importing sympy (about 0.35 CPU s in each process that writes rules, that is
every run that finishes). ``tests/ebts_ga/core/test_sum_of_products.py``
holds the two to the same text on random functions.

A term is a list of 0, 1 and ``DONT_CARE`` per variable.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

DONT_CARE = 3  # a variable the term does not mention (sympy's marker)
Term = list[int]


def sum_of_products(names: Sequence[str], minterms: Sequence[Sequence[int]], dontcares: Sequence[Sequence[int]]) -> str:
    """The minimised expression (``&``, ``|``, ``~``) true on ``minterms``, free on ``dontcares``; 'False' if none."""
    if not minterms:
        return 'False'
    true_rows = [list(t) for t in minterms]
    free_rows = [list(t) for t in dontcares]
    if any(len(t) != len(names) for t in true_rows + free_rows):
        raise ValueError(f'every row needs {len(names)} bits')
    if any(t in true_rows for t in free_rows):
        raise ValueError('a row is both true and a don\'t-care')
    chosen = _essential(_prime_implicants(true_rows + free_rows), true_rows)
    return _written([_literals(term, names) for term in chosen])


def _prime_implicants(terms: list[Term]) -> list[Term]:
    """Merge terms (sympy's ``_simplified_pairs``): those that differ in one bit, again and again, in order."""
    merged: list[Term] = []
    todo: list[int | None] = list(range(len(terms)))
    by_ones: dict[int, list[int]] = defaultdict(list)
    for n, term in enumerate(terms):
        by_ones[sum(1 for t in term if t == 1)].append(n)
    for k in range(len(terms[0])):
        for i in by_ones[k]:
            for j in by_ones[k + 1]:
                index = _one_difference(terms[i], terms[j])
                if index != -1:
                    todo[i] = todo[j] = None
                    term = terms[i][:]
                    term[index] = DONT_CARE
                    if term not in merged:
                        merged.append(term)
    if merged:
        merged = _prime_implicants(merged)
    merged.extend(terms[i] for i in todo if i is not None)
    return merged


def _one_difference(a: Term, b: Term) -> int:
    """The one position where ``a`` and ``b`` differ, or -1 (none or several)."""
    index = -1
    for x, value in enumerate(a):
        if value != b[x]:
            if index != -1:
                return -1
            index = x
    return index


def _essential(primes: list[Term], rows: list[Term]) -> list[Term]:
    """The primes left once dominated rows and columns go, greedy where none do (sympy's ``_rem_redundancy``)."""
    n_rows, n_primes = len(rows), len(primes)
    chart = [[0] * n_primes for _ in range(n_rows)]
    col_count = [0] * n_primes
    row_count = [0] * n_rows
    for p, prime in enumerate(primes):
        for r, row in enumerate(rows):
            if all(t == DONT_CARE or t == bit for t, bit in zip(prime, row, strict=True)):
                chart[r][p] = 1
                col_count[p] += 1
                row_count[r] += 1
    changed = True
    while changed:
        changed = False
        for r in range(n_rows):
            if not row_count[r]:
                continue
            row = chart[r]
            for r2 in range(n_rows):
                if r != r2 and row_count[r] and row_count[r] <= row_count[r2]:
                    row2 = chart[r2]
                    if all(row2[n] >= row[n] for n in range(n_primes)):
                        row_count[r2] = 0  # r2 is covered wherever r is
                        changed = True
                        for p, mark in enumerate(row2):
                            if mark:
                                chart[r2][p] = 0
                                col_count[p] -= 1
        columns: dict[int, list[int]] = {}
        for p in range(n_primes):
            if not col_count[p]:
                continue
            col = columns.setdefault(p, [chart[i][p] for i in range(n_rows)])
            for p2 in range(n_primes):
                if p != p2 and col_count[p2] and col_count[p] >= col_count[p2]:
                    col2 = columns.setdefault(p2, [chart[i][p2] for i in range(n_rows)])
                    if all(col[n] >= col2[n] for n in range(n_rows)):
                        col_count[p2] = 0  # p covers every row p2 covers
                        changed = True
                        for r, mark in enumerate(col2):
                            if mark and chart[r][p2]:
                                chart[r][p2] = 0
                                row_count[r] -= 1
        if not changed:
            best, most = -1, 0
            for p in range(n_primes):
                if col_count[p] > most:
                    best, most = p, col_count[p]
            if best != -1 and most > 1:  # take the prime that covers most rows: the others lose those rows
                for p in range(n_primes):
                    if p != best:
                        for r, mark in enumerate(columns[best]):
                            if mark and chart[r][p]:
                                chart[r][p] = 0
                                changed = True
                                row_count[r] -= 1
                                col_count[p] -= 1
    return [primes[p] for p in range(n_primes) if col_count[p]]


# A literal as sympy orders it: (negated, name). A term as sympy orders the terms of an Or: by its node count
# (the variables, the negations and the And), then fewer literals first, then its literals in order.
Literal = tuple[bool, str]


def _literals(term: Term, names: Sequence[str]) -> list[Literal]:
    """The term's literals in sympy's order within an And: plain variables by name, then negated ones by name."""
    return sorted((value == 0, name) for name, value in zip(names, term, strict=True) if value != DONT_CARE)


def _written(terms: list[list[Literal]]) -> str:
    if any(not literals for literals in terms):
        return 'True'  # a term with no literal holds everywhere, and so does the sum
    unique = {tuple(literals) for literals in terms}
    ordered = sorted(unique, key=lambda lits: (_nodes(lits), len(lits), lits))
    if len(ordered) == 1:
        return _product(ordered[0])
    return ' | '.join(f'({_product(t)})' if len(t) > 1 else _product(t) for t in ordered)


def _nodes(literals: tuple[Literal, ...]) -> int:
    """The term's node count as sympy counts it: each variable, each Not, and the And that joins several."""
    count = sum(2 if negated else 1 for negated, _ in literals)
    return count + (1 if len(literals) > 1 else 0)


def _product(literals: tuple[Literal, ...]) -> str:
    return ' & '.join(f'~{name}' if negated else name for negated, name in literals)

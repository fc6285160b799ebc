#!/usr/bin/python3
"""Writes the structured PLY seeds with large headers into corpus/ply/ (scripts/fuzz ply):
many elements, many properties of every type, lists with every count type, in all three
encodings. Each seed is a valid file (tests/cloud/ply_corpus_test.cpp reads them all), so
the fuzzer starts from deep inside the header and body grammar. Run: python3 make_ply_seeds.py"""
import os
import random
import struct

TYPES = [("char", "b"), ("uchar", "B"), ("short", "h"), ("ushort", "H"), ("int", "i"), ("uint", "I"),
         ("float", "f"), ("double", "d"), ("int8", "b"), ("uint8", "B"), ("int16", "h"), ("uint16", "H"),
         ("int32", "i"), ("uint32", "I"), ("float32", "f"), ("float64", "d")]
COUNT_TYPES = [("uchar", "B"), ("ushort", "H"), ("uint", "I"), ("char", "b"), ("int16", "h"), ("int32", "i")]
here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "ply")


def value(code, rng):
    if code in "fd":
        return rng.uniform(-2, 2)
    return {"b": rng.randint(0, 100), "B": rng.randint(0, 255), "h": rng.randint(-300, 300),
            "H": rng.randint(0, 60000), "i": rng.randint(-7, 7), "I": rng.randint(0, 9)}[code]


def seed(name, fmt, n_elements, n_props, records, rng):
    """A vertex element with x y z plus n_props extra properties (all types, some lists), and
    n_elements other elements of a few records each."""
    elements = []
    vprops = [("float", "f", "x", None), ("float", "f", "y", None), ("double", "d", "z", None)]
    for k in range(n_props):
        t, c = TYPES[k % len(TYPES)]
        if k % 7 == 3:
            ct, cc = COUNT_TYPES[k % len(COUNT_TYPES)]
            vprops.append((t, c, "l%d" % k, (ct, cc)))
        else:
            vprops.append((t, c, "p%d_%s" % (k, t), None))
    elements.append(("vertex", records, vprops))
    for e in range(n_elements):
        props = []
        for k in range(1 + e % 5):
            t, c = TYPES[(e + k) % len(TYPES)]
            if (e + k) % 3 == 0:
                ct, cc = COUNT_TYPES[(e + k) % len(COUNT_TYPES)]
                props.append(("int" if k == 0 and e % 4 == 0 else t, "i" if k == 0 and e % 4 == 0 else c,
                              "vertex_indices" if k == 0 and e % 4 == 0 else "q%d" % k, (ct, cc)))
            else:
                props.append((t, c, "q%d" % k, None))
        elements.append(("face" if e == 0 else "elem%d" % e, 1 + e % 3, props))
    header = "ply\nformat %s 1.0\ncomment structured seed: %d elements, %d vertex properties\n" % (
        fmt, n_elements + 1, len(vprops))
    for ename, count, props in elements:
        header += "element %s %d\n" % (ename, count)
        for t, c, pname, lst in props:
            header += ("property list %s %s %s\n" % (lst[0], t, pname)) if lst else ("property %s %s\n" % (t, pname))
    header += "end_header\n"
    order = "<" if fmt == "binary_little_endian" else ">"
    body = bytearray() if fmt != "ascii" else None
    text = []
    for ename, count, props in elements:
        for r in range(count):
            vals = []
            for t, c, pname, lst in props:
                if lst:
                    n = rng.randint(0, 4)
                    items = [rng.randint(0, records - 1) if pname == "vertex_indices" else value(c, rng) for _ in range(n)]
                    vals.append((lst[1], n))
                    vals += [(c, v) for v in items]
                else:
                    vals.append((c, value(c, rng)))
            if body is not None:
                for c, v in vals:
                    body += struct.pack(order + c, v)
            else:
                text.append(" ".join(repr(v) if isinstance(v, float) else str(v) for _, v in vals))
    data = header.encode() + (bytes(body) if body is not None else ("\n".join(text) + "\n").encode())
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
    return len(header), len(data)


rng = random.Random(2026)
for name, fmt, ne, npr, rec in [("large_header_ascii.ply", "ascii", 60, 120, 6),
                                ("large_header_binary_le.ply", "binary_little_endian", 80, 200, 5),
                                ("large_header_binary_be.ply", "binary_big_endian", 40, 90, 8),
                                ("many_elements_binary_le.ply", "binary_little_endian", 400, 10, 4)]:
    h, total = seed(name, fmt, ne, npr, rec, rng)
    print("%s: header %d bytes, file %d bytes" % (name, h, total))

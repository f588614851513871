#!/usr/bin/env python3
"""Writes the wire schema of an IDL file as a C++ table for rwbc::dds::CheckCdr.

The schema is what a reader must check before it lets the generated decoder touch a sample:
every struct's members in order, with the bound of each sequence and string and the number of
enumerators of each enum. It is read from the IDL itself, so it cannot drift from the types.

Only the subset idl/rwbc.idl uses is accepted (module, const, typedef, enum without explicit
values, @final struct, bounded string and sequence, the primitive types); anything else stops
the build with the line that has it.

    cdr_schema.py IDL OUTPUT.cpp
"""

import re
import sys

PRIMITIVES = {
    # IDL name: (C++ kind, size in bytes)
    "boolean": ("kBool", 1),
    "octet": ("kPrimitive", 1),
    "char": ("kPrimitive", 1),
    "short": ("kPrimitive", 2),
    "unsigned short": ("kPrimitive", 2),
    "long": ("kPrimitive", 4),
    "unsigned long": ("kPrimitive", 4),
    "float": ("kPrimitive", 4),
    "long long": ("kPrimitive", 8),
    "unsigned long long": ("kPrimitive", 8),
    "double": ("kPrimitive", 8),
}


class IdlError(Exception):
    pass


def tokenize(text):
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    tokens = []
    for line_no, line in enumerate(text.split("\n"), start=1):
        line = line.split("//", 1)[0]
        for m in re.finditer(r"[A-Za-z_][A-Za-z0-9_]*|\d+|::|[{}<>;,=@()\[\]:-]|\S", line):
            tokens.append((m.group(0), line_no))
    return tokens


class Parser:
    def __init__(self, tokens, path):
        self.tokens = tokens
        self.i = 0
        self.path = path
        self.consts = {}
        self.typedefs = {}  # name -> type node
        self.enums = {}  # name -> enumerator count
        self.structs = []  # (name, [(member name, type node)])
        self.struct_names = set()

    def error(self, what):
        line = self.tokens[min(self.i, len(self.tokens) - 1)][1] if self.tokens else 0
        raise IdlError(f"{self.path}:{line}: {what}")

    def peek(self, k=0):
        return self.tokens[self.i + k][0] if self.i + k < len(self.tokens) else None

    def take(self, expected=None):
        tok = self.peek()
        if tok is None:
            self.error("unexpected end of file")
        if expected is not None and tok != expected:
            self.error(f"expected '{expected}', found '{tok}'")
        self.i += 1
        return tok

    def name(self):
        tok = self.take()
        if not re.match(r"[A-Za-z_]", tok):
            self.error(f"expected a name, found '{tok}'")
        return tok

    def bound(self):
        tok = self.take()
        if tok.isdigit():
            return int(tok)
        if tok in self.consts:
            return self.consts[tok]
        self.error(f"'{tok}' is neither a number nor a constant")

    def parse(self):
        self.take("module")
        self.module = self.name()
        self.take("{")
        while self.peek() != "}":
            self.definition()
        self.take("}")
        self.take(";")
        if self.peek() is not None:
            self.error("only one module per file")

    def definition(self):
        annotations = []
        while self.peek() == "@":
            self.take("@")
            annotations.append(self.name())
        tok = self.peek()
        if tok == "const":
            self.take()
            self.type_spec()
            name = self.name()
            self.take("=")
            negative = self.peek() == "-"
            if negative:
                self.take()
            value = self.take()
            if not value.isdigit():
                self.error(f"constant {name}: only integer literals are supported")
            self.consts[name] = -int(value) if negative else int(value)
            self.take(";")
        elif tok == "typedef":
            self.take()
            spec = self.type_spec()
            name = self.name()
            if self.peek() == "[":
                self.error("arrays are not supported")
            self.typedefs[name] = spec
            self.take(";")
        elif tok == "enum":
            self.take()
            name = self.name()
            self.take("{")
            count = 0
            while True:
                self.name()
                count += 1
                if self.peek() == "=" or self.peek() == "@":
                    self.error(f"enum {name}: explicit enumerator values are not supported")
                if self.peek() == ",":
                    self.take()
                    continue
                break
            self.take("}")
            self.take(";")
            self.enums[name] = count
        elif tok == "struct":
            if annotations != ["final"]:
                self.error("every struct must be @final (XCDR1), and carry no other annotation")
            self.take()
            name = self.name()
            if self.peek() == ":":
                self.error(f"struct {name}: inheritance is not supported")
            self.take("{")
            members = []
            while self.peek() != "}":
                if self.peek() == "@":
                    self.error("member annotations (@optional, @key, ...) are not supported")
                spec = self.type_spec()
                member = self.name()
                if self.peek() == "[":
                    self.error(f"{name}.{member}: arrays are not supported")
                self.take(";")
                members.append((member, spec))
            self.take("}")
            self.take(";")
            self.structs.append((name, members))
            self.struct_names.add(name)
        else:
            self.error(f"'{tok}' is not supported here")

    def type_spec(self):
        tok = self.take()
        if tok == "unsigned":
            nxt = self.take()
            if nxt == "long" and self.peek() == "long":
                self.take()
                return ("prim", "unsigned long long")
            if nxt in ("long", "short"):
                return ("prim", "unsigned " + nxt)
            self.error(f"'unsigned {nxt}' is not a type")
        if tok == "long" and self.peek() == "long":
            self.take()
            return ("prim", "long long")
        if tok in PRIMITIVES:
            return ("prim", tok)
        if tok == "string":
            if self.peek() != "<":
                self.error("unbounded strings are not allowed (see the IDL's rules)")
            self.take("<")
            n = self.bound()
            self.take(">")
            return ("string", n)
        if tok == "sequence":
            self.take("<")
            element = self.type_spec()
            if self.peek() != ",":
                self.error("unbounded sequences are not allowed (see the IDL's rules)")
            self.take(",")
            n = self.bound()
            self.take(">")
            return ("sequence", n, element)
        if tok in ("wchar", "wstring", "any", "map", "union", "fixed", "long double"):
            self.error(f"'{tok}' is not supported")
        if tok in self.typedefs:
            return self.typedefs[tok]
        if tok in self.enums:
            return ("enum", tok, self.enums[tok])
        if tok in self.struct_names:
            return ("struct", tok)
        self.error(f"unknown type '{tok}'")


def emit(parser):
    struct_index = {name: k for k, (name, _) in enumerate(parser.structs)}
    nodes = []  # C++ initialisers of CdrNode
    node_index = {}

    def node(spec):
        key = repr(spec)
        if key in node_index:
            return node_index[key]
        kind = spec[0]
        if kind == "prim":
            cpp_kind, size = PRIMITIVES[spec[1]]
            text = f"{{CdrKind::{cpp_kind}, {size}, 0, -1, nullptr}}"
        elif kind == "string":
            text = f"{{CdrKind::kString, 1, {spec[1]}, -1, nullptr}}"
        elif kind == "enum":
            text = f'{{CdrKind::kEnum, 4, {spec[2]}, -1, "{spec[1]}"}}'
        elif kind == "struct":
            text = f'{{CdrKind::kStruct, 0, 0, {struct_index[spec[1]]}, "{spec[1]}"}}'
        else:  # sequence
            element = node(spec[2])
            text = f"{{CdrKind::kSequence, 0, {spec[1]}, {element}, nullptr}}"
        node_index[key] = len(nodes)
        nodes.append(text)
        return node_index[key]

    fields = []
    structs = []
    for name, members in parser.structs:
        first = len(fields)
        for member, spec in members:
            fields.append(f'{{"{member}", {node(spec)}}}')
        structs.append(f'{{"{parser.module}::{name}", {first}, {len(members)}}}')

    out = [
        "// Generated by idl/tools/cdr_schema.py from the IDL: do not edit.",
        '#include "rwbc/dds/cdr_check.hpp"',
        "",
        "namespace rwbc::dds::detail {",
        "",
        "namespace {",
        "const CdrNode kNodes[] = {",
    ]
    out += [f"    {n}," for n in nodes]
    out += ["};", "const CdrField kFields[] = {"]
    out += [f"    {f}," for f in fields]
    out += ["};", "const CdrStruct kStructs[] = {"]
    out += [f"    {s}," for s in structs]
    out += [
        "};",
        "}  // namespace",
        "",
        "const CdrSchema kIdlSchema{kNodes, kFields, kStructs, sizeof kStructs / sizeof kStructs[0]};",
        "",
        "}  // namespace rwbc::dds::detail",
        "",
    ]
    return "\n".join(out)


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        parser = Parser(tokenize(f.read()), argv[1])
    try:
        parser.parse()
    except IdlError as e:
        print(f"cdr_schema.py: {e}", file=sys.stderr)
        return 1
    with open(argv[2], "w", encoding="utf-8") as f:
        f.write(emit(parser))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

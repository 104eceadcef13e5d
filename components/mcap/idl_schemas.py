#!/usr/bin/env python3
"""The MCAP schemas of the topic types: each type's IDL as one self-contained text.

    idl_schemas.py --out FILE.hpp IDL_DIR NAME...    a C++ header (build time, the recorder)
    idl_schemas.py --print IDL_DIR NAME              one schema's text on stdout

For idl/NAME.idl: its #include'd files are inlined (each once), comments dropped, and every
constant expression folded to its number: the const declarations themselves, the bounds of
sequence<T, N> and string<N>, and array dimensions T name[N] (readers such as
@foxglove/omgidl-parser take no expressions like `kMaxDof * kMaxHorizon` or scoped names like
`pgpc::bounds::kMaxArms` there). The schema name is the scoped name of the file's one struct
(e.g. pgpc::DriveCommand), which is what a reader needs as the root definition.

Constants are resolved by their last name component; two different constants of one name in the
files read are refused (no IDL scoping rules needed for this project's files). Anything not
understood stops the build with the file and the text.
"""
import ast
import argparse
import operator
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)
CONST = re.compile(r'\bconst\s+([A-Za-z_][\w\s:]*?)\s+([A-Za-z_]\w*)\s*=\s*([^;]+);')
BOUNDED = re.compile(r'\b(sequence\s*<[^,<>]+,|string\s*<|wstring\s*<)([^<>]+)>')
ARRAY = re.compile(r'\[([^\[\]]+)\]')
NAME_REF = re.compile(r'[A-Za-z_]\w*(?:\s*::\s*[A-Za-z_]\w*)*')
OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
       ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.LShift: operator.lshift,
       ast.RShift: operator.rshift, ast.BitOr: operator.or_, ast.BitAnd: operator.and_,
       ast.BitXor: operator.xor}


def fail(where, text):
    sys.exit(f"idl_schemas.py: {where}: {text}")


def strip_comments(text):
    text = re.sub(r'/\*.*?\*/', '', text, flags=re.S)
    return re.sub(r'//[^\n]*', '', text)


def read(idl_dir, name, seen):
    """The comment-free text of NAME with its includes inlined (each file once)."""
    path = os.path.join(idl_dir, name)
    if path in seen:
        return ''
    seen.add(path)
    try:
        with open(path, encoding='utf-8') as f:
            text = strip_comments(f.read())
    except OSError as e:
        fail(path, e.strerror)
    return INCLUDE.sub(lambda m: read(idl_dir, m.group(1), seen), text)


def evaluate(expr, values, where):
    names = {}

    def name_of(m):
        last = re.split(r'\s*::\s*', m.group(0))[-1]
        if last not in values:
            fail(where, f"unknown constant '{m.group(0)}' in '{expr}'")
        key = f"_c{len(names)}"
        names[key] = values[last]
        return key

    try:
        tree = ast.parse(NAME_REF.sub(name_of, expr.strip()).replace('/', '//'), mode='eval')
    except SyntaxError:
        fail(where, f"cannot fold '{expr.strip()}'")

    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int):
            return node.value
        if isinstance(node, ast.Name) and node.id in names:
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in OPS:
            return OPS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            value = walk(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        fail(where, f"cannot fold '{expr.strip()}' (integers and + - * / % << >> | & ^ only)")

    return walk(tree)


def constants(idl_dir):
    """Every integer constant of every .idl file: last name -> value."""
    declared = {}
    for entry in sorted(os.listdir(idl_dir)):
        if entry.endswith('.idl'):
            for m in CONST.finditer(read(idl_dir, entry, set())):
                declared.setdefault(m.group(2), set()).add((m.group(3).strip(), entry))
    values = {}
    pending = dict(declared)
    while pending:
        progressed = False
        for name, exprs in list(pending.items()):
            results = set()
            for expr, entry in exprs:
                refs = [re.split(r'\s*::\s*', r)[-1] for r in NAME_REF.findall(expr)]
                if any(r not in values for r in refs):
                    if any(r not in declared for r in refs):
                        fail(entry, f"'{name} = {expr}' names an unknown constant")
                    break
                results.add(evaluate(expr, values, entry))
            else:
                if len(results) != 1:
                    fail(idl_dir, f"constant '{name}' has different values {sorted(results)}")
                values[name] = results.pop()
                del pending[name]
                progressed = True
        if not progressed:
            fail(idl_dir, f"constants defined in a cycle: {sorted(pending)}")
    return values


def schema(idl_dir, name, values):
    """(scoped root name, self-contained IDL text) of idl/NAME.idl."""
    where = os.path.join(idl_dir, name + '.idl')
    text = read(idl_dir, name + '.idl', set())
    text = CONST.sub(lambda m: f"const {' '.join(m.group(1).split())} {m.group(2)} = "
                               f"{evaluate(m.group(3), values, where)};", text)
    text = BOUNDED.sub(lambda m: f"{m.group(1)}{'' if m.group(1).endswith('<') else ' '}"
                                 f"{evaluate(m.group(2), values, where)}>", text)
    text = ARRAY.sub(lambda m: f"[{evaluate(m.group(1), values, where)}]", text)
    lines = [line.rstrip() for line in text.splitlines()]
    text = re.sub(r'\n{2,}', '\n', '\n'.join(lines)).strip() + '\n'
    # The root type: the file's one struct, scoped by the modules around it.
    scope, root = [], []
    for m in re.finditer(r'\b(module|struct)\s+([A-Za-z_]\w*)\s*\{|\{|\}', text):
        if m.group(1) == 'module':
            scope.append(m.group(2))
        elif m.group(1) == 'struct':
            root.append('::'.join(scope + [m.group(2)]))
            scope.append(None)
        elif m.group(0) == '{':
            scope.append(None)
        elif scope:
            scope.pop()
    if len(root) != 1:
        fail(where, f"expected one struct, found {root}")
    header = f"// {name}.idl for MCAP: includes inlined, constants folded (components/mcap/idl_schemas.py)\n"
    return root[0], header + text


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out')
    parser.add_argument('--print', action='store_true')
    parser.add_argument('idl_dir')
    parser.add_argument('names', nargs='+')
    args = parser.parse_args()
    values = constants(args.idl_dir)
    schemas = [(n,) + schema(args.idl_dir, n, values) for n in args.names]
    if args.print:
        for _, _, text in schemas:
            sys.stdout.write(text)
        return
    if not args.out:
        parser.error('--out FILE or --print')
    out = ['#pragma once',
           '// Generated by components/mcap/idl_schemas.py from idl/*.idl at build time: the MCAP',
           '// schema (encoding omgidl) of each topic type. Never edit; never commit.',
           '',
           'namespace pgpc::mcap {',
           '',
           'struct IdlSchema {',
           '  const char* file;  ///< idl/<file>.idl',
           '  const char* name;  ///< scoped name of the root struct',
           '  const char* text;  ///< self-contained IDL',
           '};',
           '',
           'inline constexpr IdlSchema kTopicSchemas[] = {']
    for file, root, text in schemas:
        if ')pgpcidl"' in text:
            fail(file, 'the text holds the raw string delimiter')
        out.append(f'    {{"{file}", "{root}", R"pgpcidl({text})pgpcidl"}},')
    out += ['};', '', '}  // namespace pgpc::mcap', '']
    new = '\n'.join(out)
    try:
        with open(args.out, encoding='utf-8') as f:
            if f.read() == new:
                return
    except OSError:
        pass
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out + '.part', 'w', encoding='utf-8') as f:
        f.write(new)
    os.replace(args.out + '.part', args.out)


if __name__ == '__main__':
    main()

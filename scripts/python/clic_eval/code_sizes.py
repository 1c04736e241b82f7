"""Class and function sizes of the C++ core: ``scripts/code_sizes``.

    code_sizes.py [--root DIR] [--top N] [--json FILE]

Parses every .cpp under src/core (with libclang, `pip install libclang`; the headers they include
come with them) and reports the classes and structs of the project with the most data members
(non-static fields, nested types counted apart) and the longest function bodies (lines from the
opening to the closing brace), each with its file and line. The house style's limits: about 25
data members per class, about 80 lines per function.
"""

import argparse
import json
import sys
from pathlib import Path

import clang.cindex as ci


def compile_args(root):
    return ["-x", "c++", "-std=c++17", f"-I{root}/include", f"-I{root}/src/core/estimator", "-I/usr/include/eigen3",
            "-I/usr/include/pcl-1.13", "-I/usr/include/opencv4"]


def walk(cursor, root, classes, functions):
    for c in cursor.get_children():
        loc = c.location.file.name if c.location.file else ""
        if not loc.startswith(str(root)) or "/test/" in loc:
            continue
        if c.kind in (ci.CursorKind.CLASS_DECL, ci.CursorKind.STRUCT_DECL) and c.is_definition():
            fields = [f for f in c.get_children() if f.kind == ci.CursorKind.FIELD_DECL]
            name = c.type.spelling
            classes[name] = {"name": name, "fields": len(fields), "file": str(Path(loc).relative_to(root)),
                             "line": c.location.line}
        if c.kind in (ci.CursorKind.FUNCTION_DECL, ci.CursorKind.CXX_METHOD, ci.CursorKind.CONSTRUCTOR,
                      ci.CursorKind.DESTRUCTOR, ci.CursorKind.FUNCTION_TEMPLATE) and c.is_definition():
            body = [b for b in c.get_children() if b.kind == ci.CursorKind.COMPOUND_STMT]
            if body:
                lines = body[0].extent.end.line - body[0].extent.start.line + 1
                key = (loc, c.location.line)
                functions[key] = {"name": c.semantic_parent.spelling + "::" + c.spelling if c.semantic_parent else c.spelling,
                                  "lines": lines, "file": str(Path(loc).relative_to(root)), "line": c.location.line}
        walk(c, root, classes, functions)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--root", default=str(Path(__file__).resolve().parents[3]))
    p.add_argument("--top", type=int, default=12)
    p.add_argument("--json")
    args = p.parse_args(argv)
    root = Path(args.root).resolve()
    index = ci.Index.create()
    classes, functions = {}, {}
    for src in sorted((root / "src" / "core").rglob("*.cpp")):
        tu = index.parse(str(src), args=compile_args(root))
        walk(tu.cursor, root, classes, functions)
    by_fields = sorted(classes.values(), key=lambda c: -c["fields"])
    by_lines = sorted(functions.values(), key=lambda f: -f["lines"])
    print(f"classes with the most data members (of {len(classes)}):")
    for c in by_fields[:args.top]:
        print(f"  {c['fields']:3d}  {c['name']}  ({c['file']}:{c['line']})")
    print(f"longest functions (of {len(functions)}):")
    for f in by_lines[:args.top]:
        print(f"  {f['lines']:4d}  {f['name']}  ({f['file']}:{f['line']})")
    over = [c for c in by_fields if c["fields"] > 25], [f for f in by_lines if f["lines"] > 80]
    print(f"over the house limits: {len(over[0])} classes with more than 25 data members, "
          f"{len(over[1])} functions over 80 lines")
    if args.json:
        Path(args.json).write_text(json.dumps({"classes": by_fields, "functions": by_lines}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

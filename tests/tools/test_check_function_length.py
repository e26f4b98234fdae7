"""tools/check-function-length: it fails on a long function, and only on one."""
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TOOL = os.path.join(ROOT, "tools", "check-function-length")


def _check(tmp_path, name, text, limit=10):
    path = tmp_path / name
    path.write_text(text)
    return subprocess.run([sys.executable, TOOL, "--max-lines", str(limit), str(path)],
                          capture_output=True, text=True)


def _cpp_body(lines):
    return "".join(f"  x += {i};  // {{ not a brace\n" for i in range(lines))


def test_a_cpp_function_one_line_too_long_is_named(tmp_path):
    text = ("namespace a {\nclass K {\n public:\n  int F(int x) const {\n" + _cpp_body(7) +
            "    return x;\n  }\n};\nint G(int x) {\n" + _cpp_body(9) + "}\n}  // namespace a\n")
    proc = _check(tmp_path, "k.cc", text)
    # F: signature + 7 + return + brace = 10 lines; G: 11.
    assert proc.returncode == 1
    assert proc.stdout.splitlines() == [f"{tmp_path / 'k.cc'}:15: G is 11 lines "
                                        "(at most 10; split it into named steps)"]


def test_braces_in_strings_lambdas_and_blocks_stay_inside_their_function(tmp_path):
    text = ('void F() {\n  const char* s = "}}}";\n  auto f = [] { return 1; };\n'
            '  if (f()) {\n    s = "{";\n  }\n}\nstruct S {\n  int a;\n};\n')
    assert _check(tmp_path, "s.cc", text, limit=7).returncode == 0
    assert _check(tmp_path, "s.cc", text, limit=6).returncode == 1


def test_a_python_function_too_long_is_named(tmp_path):
    text = "def f():\n" + "".join(f"    x = {i}\n" for i in range(10)) + "\n\ndef g():\n    pass\n"
    proc = _check(tmp_path, "m.py", text)
    assert proc.returncode == 1 and ": f is 11 lines" in proc.stdout and " g " not in proc.stdout

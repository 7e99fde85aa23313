#!/usr/bin/python3
"""Fails when the tree invokes a program, imports a Python module or names a
system file that scripts/install-deps does not install.

    install_deps_coverage.py SOURCE_DIR PACKAGE_LIST

PACKAGE_LIST is install-deps's own list (scripts/deps/packages.txt). Every
file of the repository (git's tracked and untracked-but-not-ignored files, or
a walk that skips build folders and .git without git) is scanned for what it
runs:
  - shell scripts (by shebang or .sh), markdown code blocks, .launch commands:
    the word at each command position (after |, &&, ;, $(, exec, env,
    xvfb-run -a ... and the like), names probed with `command -v`, Python code
    given to python3 -c or on a here-document;
  - Python files: imports, subprocess/os argv[0]s, the shebang;
  - C and C++: the string literals of a statement that builds or runs a
    command (a call to system, popen, exec*, RunTool, ResolveProgram, or a
    variable named cmd, command, script) read as shell text, or for their
    imports when they are Python code;
  - CMake: find_program names and COMMAND argv[0]s;
  - anywhere: absolute paths under /usr, /etc, /bin, /sbin, /lib.
A program is looked up on Debian's PATH (not the caller's, which may hold a
pyenv or /usr/local shadow), symlinks and alternatives resolved, and its
owner found with dpkg -S; a module is found by /usr/bin/python3 -I. The owner
must be a listed package, in the hard-dependency closure of the list (Depends
and Pre-Depends, first alternative: what apt installs with
--no-install-recommends), or in the base system (Essential or priority
required: what debootstrap's minbase has, and their closure). A shell script
that a program resolves to (xvfb-run) is scanned too, one level deep: what it
calls must be covered the same way.

A name found where the tree certainly runs it (a shell script's command, a
launch file's command, a probed name, a CMake COMMAND, an argument of
system/popen/exec, a recursed script) must also exist: missing, it fails. A
word that only may be a command (a C++ literal's words, a markdown block's)
is checked when it resolves and otherwise ignored, since most such words are
not programs.

Each failure names the file and line of the use, the program and the package
that provides it. Exits 0 when everything is covered, 1 otherwise.
"""

import ast
import json
import os
import re
import subprocess
import sys
from collections import defaultdict
from dataclasses import dataclass, field

# Debian's default PATH for root, /usr/local left out: nothing there comes
# from a package, and a fresh machine has nothing in it.
SYSTEM_PATH = ["/usr/sbin", "/usr/bin", "/sbin", "/bin"]

# Names the tree runs that exist on no machine yet. Keep it short; say why.
EXPECTED_MISSING = {
}

SHELL_BUILTINS = set("""
    : . [ [[ ]] alias bg bind break builtin caller cd command compgen complete compopt
    continue declare dirs disown echo enable eval exec exit export false fc fg getopts
    hash help history jobs kill let local logout mapfile popd printf pushd pwd read
    readarray readonly return set shift shopt source suspend test times trap true type
    typeset ulimit umask unalias unset wait
""".split())
SHELL_KEYWORDS_BEFORE_COMMAND = {"if", "then", "else", "elif", "do", "while", "until", "!", "{", "time",
                                 "fi", "done", "}", "esac"}
# Programs that run another program: {name: (options taking a value, positional
# arguments before the command)}.
WRAPPERS = {
    "env": ({"-u", "--unset", "-C", "--chdir", "-S", "--split-string"}, 0),
    "nice": ({"-n", "--adjustment"}, 0),
    "nohup": (set(), 0),
    "setsid": (set(), 0),
    "stdbuf": ({"-i", "-o", "-e"}, 0),
    "timeout": ({"-s", "--signal", "-k", "--kill-after"}, 1),
    "xvfb-run": ({"-e", "--error-file", "-f", "--auth-file", "-n", "--server-num", "-p",
                  "--xauth-protocol", "-s", "--server-args", "-w", "--wait"}, 0),
    "sudo": ({"-u", "--user", "-g", "--group", "-C", "-D", "-h", "-p", "-r", "-t", "-U"}, 0),
    "chrt": ({"-T", "-P", "-D"}, 1),
    "taskset": (set(), 1),
    "ionice": ({"-c", "-n", "-p"}, 0),
    "xargs": ({"-a", "-d", "-E", "-I", "-L", "-n", "-P", "-s"}, 0),
    "exec": ({"-a"}, 0),
    "command": (set(), 0),
    "time": ({"-f", "-o"}, 0),
}
PYTHON_NAME = re.compile(r"^python3(\.\d+)?$|^python$")
PROGRAM_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
SYSTEM_FILE = re.compile(r"(?<![\w.$/@{-])/(?:usr|etc|bin|sbin|lib)/[A-Za-z0-9_.+/-]*[A-Za-z0-9_+]")
SKIP_DIRS = {".git", "__pycache__"}


@dataclass
class Use:
    kind: str       # "program", "module" or "file"
    name: str
    where: str      # "path:line" in the tree (or in a recursed script)
    sure: bool      # certainly run: a missing one is a failure
    via: "Use" = None  # the use of the script this one was found in
    via_package: str = ""


@dataclass
class Collector:
    uses: list = field(default_factory=list)

    def add(self, kind, name, where, sure, via=None):
        self.uses.append(Use(kind, name, where, sure, via))


# ---------------------------------------------------------------- shell -----

class ShellLexer:
    """A lenient lexer for POSIX shell and bash: yields words (with whether
    they were expanded), operators and here-document bodies, recursing into
    $( ), <( ) and backquotes. It never raises; unbalanced input (a fragment
    from a C++ literal) ends where the text ends."""

    def __init__(self, text, line, sink):
        self.s = text
        self.i = 0
        self.line = line
        self.sink = sink  # called with (nested_text, line) for command substitutions

    def peek(self, k=0):
        """The character k ahead; "\x00" past the end, which no test matches
        (an empty string would be `in` every string)."""
        j = self.i + k
        return self.s[j] if j < len(self.s) else "\x00"

    def advance(self, n=1):
        for _ in range(n):
            if self.i < len(self.s):
                if self.s[self.i] == "\n":
                    self.line += 1
                self.i += 1

    def matching(self, open_, close):
        """Skips to after the `close` matching an already consumed `open_`,
        respecting quotes; returns the text between."""
        depth = 1
        start = self.i
        while self.i < len(self.s):
            c = self.s[self.i]
            if c == "\\":
                self.advance(2)
                continue
            if c == "'":
                self.advance()
                while self.i < len(self.s) and self.s[self.i] != "'":
                    self.advance()
                self.advance()
                continue
            if c == '"':
                self.advance()
                while self.i < len(self.s) and self.s[self.i] != '"':
                    if self.s[self.i] == "\\":
                        self.advance()
                    self.advance()
                self.advance()
                continue
            if c == "#" and open_ == "(" and (self.i == 0 or self.s[self.i - 1] in " \t\n;("):
                while self.i < len(self.s) and self.s[self.i] != "\n":
                    self.advance()
                continue
            if self.s.startswith(open_, self.i) and open_ != close:
                depth += 1
            elif self.s.startswith(close, self.i):
                depth -= 1
                if depth == 0:
                    text = self.s[start:self.i]
                    self.advance(len(close))
                    return text
            self.advance()
        return self.s[start:]

    def substitution(self):
        """At `$(`, `<(`, `>(` or a backquote (consumed): hands the nested
        commands to the sink."""
        line = self.line
        if self.s[self.i - 1] == "`":
            start = self.i
            while self.i < len(self.s) and self.s[self.i] != "`":
                if self.s[self.i] == "\\":
                    self.advance()
                self.advance()
            text = self.s[start:self.i]
            self.advance()
        else:
            text = self.matching("(", ")")
        self.sink(text, line)

    def tokens(self):
        """Yields ("word", value, expanded, line), ("op", op, line) and
        ("heredoc", delimiter, body, line)."""
        pending_heredocs = []
        word, expanded, in_word, word_line = "", False, False, self.line

        def flush():
            nonlocal word, expanded, in_word
            if in_word:
                tok = ("word", word, expanded, word_line)
                word, expanded, in_word = "", False, False
                return tok
            return None

        while self.i < len(self.s):
            c = self.peek()
            if not in_word:
                word_line = self.line
            if c == "\\" and self.peek(1) == "\n":
                self.advance(2)
                continue
            if c == "\\":
                word += self.peek(1)
                in_word = True
                self.advance(2)
                continue
            if c in " \t\r":
                t = flush()
                if t:
                    yield t
                self.advance()
                continue
            if c == "\n":
                t = flush()
                if t:
                    yield t
                yield ("op", "\n", self.line)
                self.advance()
                for delim, strip_tabs in pending_heredocs:
                    body_line = self.line
                    body = []
                    while self.i < len(self.s):
                        end = self.s.find("\n", self.i)
                        end = len(self.s) if end < 0 else end
                        text = self.s[self.i:end]
                        self.advance(end - self.i + 1)
                        if (text.lstrip("\t") if strip_tabs else text) == delim:
                            break
                        body.append(text)
                    yield ("heredoc", delim, "\n".join(body), body_line)
                pending_heredocs = []
                continue
            if c == "#" and not in_word:
                while self.i < len(self.s) and self.s[self.i] != "\n":
                    self.advance()
                continue
            if c == "'":
                in_word = True
                self.advance()
                start = self.i
                while self.i < len(self.s) and self.s[self.i] != "'":
                    self.advance()
                word += self.s[start:self.i]
                self.advance()
                continue
            if c == '"':
                in_word = True
                self.advance()
                while self.i < len(self.s) and self.s[self.i] != '"':
                    d = self.peek()
                    if d == "\\":
                        word += self.peek(1)
                        self.advance(2)
                    elif d == "$" and self.peek(1) == "(" and self.peek(2) != "(":
                        self.advance(2)
                        self.substitution()
                        expanded = True
                    elif d == "`":
                        self.advance()
                        self.substitution()
                        expanded = True
                    elif d == "$":
                        expanded = True
                        word += d
                        self.advance()
                    else:
                        word += d
                        self.advance()
                self.advance()
                continue
            if c == "$" and self.peek(1) == "(" and self.peek(2) == "(":
                self.advance(3)
                self.matching("((", "))")
                in_word, expanded = True, True
                continue
            if c == "$" and self.peek(1) == "(":
                self.advance(2)
                self.substitution()
                in_word, expanded = True, True
                continue
            if c == "$" and self.peek(1) == "{":
                self.advance(2)
                self.matching("{", "}")
                in_word, expanded = True, True
                continue
            if c == "$":
                in_word, expanded = True, True
                word += c
                self.advance()
                continue
            if c == "`":
                self.advance()
                self.substitution()
                in_word, expanded = True, True
                continue
            if c in "<>" and self.peek(1) == "(":
                t = flush()
                if t:
                    yield t
                self.advance(2)
                self.substitution()
                yield ("word", "", True, self.line)
                continue
            if c in "<>":
                # a file descriptor number right before the redirection is part of it
                if in_word and word.isdigit() and not expanded:
                    word, in_word = "", False
                t = flush()
                if t:
                    yield t
                op = c
                self.advance()
                if c == "<" and self.peek() == "<" and self.peek(1) != "<":
                    self.advance()
                    strip = self.peek() == "-"
                    if strip:
                        self.advance()
                    while self.peek() in " \t":
                        self.advance()
                    start = self.i
                    while self.i < len(self.s) and self.s[self.i] not in " \t\n;|&<>)":
                        self.advance()
                    delim = self.s[start:self.i].replace("'", "").replace('"', "").replace("\\", "")
                    pending_heredocs.append((delim, strip))
                    yield ("op", "<<", self.line)
                    continue
                while self.peek() in "<>&|":
                    op += self.peek()
                    self.advance()
                if op.endswith("&") and (self.peek().isdigit() or self.peek() == "-"):
                    self.advance()  # >&2, <&-
                    yield ("op", "redir-fd", self.line)
                else:
                    yield ("op", "redir", self.line)
                continue
            if c == "&" and self.peek(1) == ">":
                t = flush()
                if t:
                    yield t
                self.advance(2)
                if self.peek() == ">":
                    self.advance()
                yield ("op", "redir", self.line)
                continue
            if c in "|&;()":
                t = flush()
                if t:
                    yield t
                op = c
                self.advance()
                if self.peek() == c and c in "|&;":
                    op += c
                    self.advance()
                elif c == "|" and self.peek() == "&":
                    op += "&"
                    self.advance()
                yield ("op", op, self.line)
                continue
            word += c
            in_word = True
            self.advance()
        t = flush()
        if t:
            yield t


def scan_shell(text, where_file, first_line, col, sure, via=None):
    """Records the programs a shell text runs, and the Python code it hands
    to python3, in col."""
    functions = set(re.findall(r"(?m)^\s*(?:function\s+)?([A-Za-z_][\w-]*)\s*\(\s*\)", text))
    functions |= set(re.findall(r"(?m)^\s*function\s+([A-Za-z_][\w-]*)", text))
    _scan_shell(text, where_file, first_line, col, sure, via, functions)


def _scan_shell(text, where_file, first_line, col, sure, via, functions):
    nested = []
    lexer = ShellLexer(text, first_line, lambda t, l: nested.append((t, l)))
    toks = list(lexer.tokens())
    # Split into simple commands; here-document bodies attach to the command
    # before them.
    commands = []  # [(words, heredoc bodies)], words = [(value, expanded, line, after_redirect)]
    words, bodies = [], []
    redirect_next = False
    case_depth = 0
    in_case_pattern = False
    awaiting_case_in = False
    for tok in toks:
        if tok[0] == "heredoc":
            if commands or words:
                (commands[-1][1] if not words and commands else bodies).append((tok[2], tok[3]))
            continue
        if tok[0] == "op":
            op = tok[1]
            if op in ("redir", "<<"):
                redirect_next = True
                continue
            if op == "redir-fd":
                continue
            if in_case_pattern:
                if op == ")":
                    in_case_pattern = False
                continue
            if op == "(" and words and len(words) == 1 and not words[0][1]:
                # name() { ...: a function definition
                functions.add(words[0][0])
                words = []
                continue
            if op == ";;" and case_depth:
                in_case_pattern = True
            if words or bodies:
                commands.append((words, bodies))
            words, bodies = [], []
            redirect_next = False
            continue
        _, value, expanded, line = tok
        if in_case_pattern:
            if value == "esac" and not expanded:
                case_depth -= 1
                in_case_pattern = False
            continue
        if awaiting_case_in:
            if value == "in" and not expanded:
                awaiting_case_in = False
                in_case_pattern = True
            continue
        if not words and value == "case" and not expanded:
            case_depth += 1
            awaiting_case_in = True
            continue
        if not words and value == "esac" and not expanded:
            case_depth = max(0, case_depth - 1)
            continue
        words.append((value, expanded, line, redirect_next))
        redirect_next = False
    if words or bodies:
        commands.append((words, bodies))

    for words, bodies in commands:
        argv = [w for w in words if not w[3]]
        _record_command(argv, bodies, where_file, col, sure, via, functions)
    for text2, line2 in nested:
        _scan_shell(text2, where_file, line2, col, sure, via, functions)


def _record_command(argv, bodies, where_file, col, sure, via, functions):
    i = 0
    while i < len(argv):
        value, expanded, line, _ = argv[i]
        where = f"{where_file}:{line}"
        if expanded:
            return
        if re.match(r"^[A-Za-z_][A-Za-z0-9_]*(\[[^]]*\])?\+?=", value):  # VAR=value
            i += 1
            continue
        if value in SHELL_KEYWORDS_BEFORE_COMMAND:
            i += 1
            continue
        if value in ("for", "select", "function", "[[", "[", "test", "((", "case", "in"):
            return
        name = value
        if name in ("command", "type", "hash", "which") and i + 1 < len(argv) and \
                (name != "command" or argv[i + 1][0] in ("-v", "-V")):
            for w in argv[i + 1:]:
                if not w[1] and not w[0].startswith("-"):
                    _record_program(w[0], f"{where_file}:{w[2]}", col, True, via, functions)
            return
        if name in WRAPPERS:
            if name not in SHELL_BUILTINS:
                _record_program(name, where, col, sure, via, functions)
            value_opts, positionals = WRAPPERS[name]
            i += 1
            while i < len(argv):
                opt = argv[i][0]
                if opt == "--":
                    i += 1
                    break
                if opt.startswith("-") and len(opt) > 1:
                    i += 2 if (opt in value_opts) else 1
                    continue
                if name == "env" and "=" in opt:
                    i += 1
                    continue
                break
            i += positionals
            continue
        _record_program(name, where, col, sure, via, functions)
        if PYTHON_NAME.match(os.path.basename(name)):
            rest = argv[i + 1:]
            for k, w in enumerate(rest):
                if w[0] == "-c" and k + 1 < len(rest):
                    scan_python(rest[k + 1][0], where_file, rest[k + 1][2], col, sure, via)
                    break
                if not w[0].startswith("-"):
                    break
            for body, body_line in bodies:
                scan_python(body, where_file, body_line, col, sure, via)
        return


def _record_program(name, where, col, sure, via, functions):
    if not name or name in SHELL_BUILTINS or name in functions:
        return
    if name.startswith("/"):
        if re.match(r"^/[A-Za-z0-9_.+/-]+$", name):
            col.add("program", name, where, sure, via)
        return
    if "/" in name or not PROGRAM_NAME.match(name):
        return  # a path into the tree or the build, or not a name at all
    col.add("program", name, where, sure, via)


# --------------------------------------------------------------- python -----

SUBPROCESS_CALLS = {"run", "call", "check_call", "check_output", "Popen", "getoutput", "getstatusoutput"}
OS_CALLS = {"system", "popen", "execv", "execve", "execvp", "execvpe", "execl", "execle", "execlp",
            "execlpe", "spawnv", "spawnvp", "spawnl", "spawnlp", "posix_spawn", "posix_spawnp"}


def scan_python(text, where_file, first_line, col, sure, via=None, imports_only=False):
    try:
        tree = ast.parse(text)
    except (SyntaxError, ValueError):
        for m in re.finditer(r"(?m)(?:^|;)\s*(?:from\s+([A-Za-z_][\w.]*)\s+import|import\s+([A-Za-z_][\w.]*))", text):
            line = first_line + text.count("\n", 0, m.start())
            col.add("module", m.group(1) or m.group(2), f"{where_file}:{line}", False, via)
        return
    for node in ast.walk(tree):
        line = first_line + getattr(node, "lineno", 1) - 1
        where = f"{where_file}:{line}"
        if isinstance(node, ast.Import):
            for a in node.names:
                col.add("module", a.name, where, sure, via)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            col.add("module", node.module, where, sure, via)
        elif isinstance(node, ast.Call) and not imports_only:
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            owner = f.value.id if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) else ""
            if owner == "shutil" and name == "which" and node.args and isinstance(node.args[0], ast.Constant):
                _record_program(str(node.args[0].value), where, col, sure, via, set())
                continue
            if not ((owner == "subprocess" and name in SUBPROCESS_CALLS) or (owner == "os" and name in OS_CALLS)):
                continue
            if not node.args:
                continue
            a = node.args[0]
            while isinstance(a, ast.BinOp):  # ["dpkg-query", "-S"] + paths
                a = a.left
            shell = owner == "os" and name in ("system", "popen") or name in ("getoutput", "getstatusoutput") or \
                any(k.arg == "shell" and isinstance(k.value, ast.Constant) and k.value.value for k in node.keywords)
            if isinstance(a, (ast.List, ast.Tuple)) and a.elts and isinstance(a.elts[0], ast.Constant) \
                    and isinstance(a.elts[0].value, str):
                _record_program(a.elts[0].value, where, col, sure, via, set())
            elif isinstance(a, ast.Constant) and isinstance(a.value, str):
                if shell:
                    scan_shell(a.value, where_file, line, col, sure, via)
                else:
                    _record_program(a.value, where, col, sure, via, set())


# ------------------------------------------------------------------ C++ -----

CPP_LITERAL = re.compile(r'''(?P<raw>R"(?P<d>[^()\\ ]{0,16})\((?P<rbody>.*?)\)(?P=d)")'''
                         r'''|(?P<str>"(?P<body>(?:[^"\\\n]|\\.)*)")'''
                         r"""|(?P<chr>'(?:[^'\\\n]|\\.)*')"""
                         r"|(?P<lc>//[^\n]*)|(?P<bc>/\*.*?\*/)", re.S)
# A call that runs its string argument (or argv) as a command.
CPP_EXEC_CALL = re.compile(r"\b(system|popen|execlp?|execvp?|execle|posix_spawnp?)\s*\(\s*$")
# A statement that builds or runs a command: a call that runs, finds or
# starts a program, or a variable named for a command line.
CPP_COMMAND_STATEMENT = re.compile(
    r"\b(system|popen|exec[lv]p?e?|posix_spawnp?|ResolveProgram|RunTool|Start)\s*\("
    r"|\b\w*(cmd|command|script|shell)\w*\s*(\+?=|\(|\{)", re.I)
ESCAPES = {"n": "\n", "t": "\t", "\\": "\\", '"': '"', "'": "'", "r": "\r"}
PYTHON_CODE = re.compile(r"(?:^|;)\s*(?:from\s+\w[\w.]*\s+import\s|import\s+\w)")


def scan_cpp(text, path, col):
    """Reads the string literals of statements that build or run a command
    as shell text (words at command positions), Python code among them for
    its imports, and any literal for system file paths."""
    literals = []  # (start, end, body)
    blank = list(text)  # the code with literals and comments blanked, for statement bounds
    for m in CPP_LITERAL.finditer(text):
        for k in range(m.start(), m.end()):
            if blank[k] != "\n":
                blank[k] = " "
        if m.group("raw"):
            literals.append((m.start(), m.end(), m.group("rbody")))
        elif m.group("str"):
            body = re.sub(r"\\(.)", lambda e: ESCAPES.get(e.group(1), e.group(1)), m.group("body"))
            literals.append((m.start(), m.end(), body))
    code = "".join(blank)
    for start, end, body in literals:
        line = text.count("\n", 0, start) + 1
        find_system_files(body, path, line, col)
        begin = max(code.rfind(c, 0, start) for c in ";{}") + 1
        finish = min((x for x in (code.find(c, end) for c in ";{") if x >= 0), default=len(code))
        if not CPP_COMMAND_STATEMENT.search(code[begin:finish]):
            continue
        if PYTHON_CODE.search(body):
            scan_python(body, path, line, col, sure=False, imports_only=True)
            continue
        sure = bool(CPP_EXEC_CALL.search(code[max(0, start - 40):start]))
        scan_shell(body, path, line, col, sure)


# ---------------------------------------------------------------- CMake -----

def scan_cmake(text, path, col):
    clean = re.sub(r"(?m)#.*$", "", text)
    for m in re.finditer(r"\bfind_program\s*\(([^)]*)\)", clean, re.I):
        args = m.group(1).split()
        line = text.count("\n", 0, m.start()) + 1
        names = []
        if "NAMES" in args:
            for a in args[args.index("NAMES") + 1:]:
                if a.isupper() and a not in names:
                    break
                names.append(a)
        elif len(args) > 1:
            names = [args[1]]
        for n in names:
            _record_program(n.strip('"'), f"{path}:{line}", col, True, None, set())
    for m in re.finditer(r"\bCOMMAND\s+(\S+)", clean):
        argv0 = m.group(1).strip('"')
        if "$" in argv0 or argv0.startswith("<"):
            continue  # a variable or generator expression: found by find_program or a target
        line = text.count("\n", 0, m.start()) + 1
        _record_program(argv0, f"{path}:{line}", col, True, None, set())


def project_programs(files, src):
    """What the build makes or the tree ships: executables and configured
    scripts by name, and tracked executable files."""
    names = set()
    for rel in files:
        base = os.path.basename(rel)
        if base == "CMakeLists.txt" or base.endswith(".cmake"):
            text = read(os.path.join(src, rel))
            names |= set(re.findall(r"\badd_executable\s*\(\s*([\w.+-]+)", text))
            names |= set(re.findall(r"\bOUTPUT_NAME\s+\"?([\w.+-]+)", text))
            for out in re.findall(r"\bconfigure_file\s*\(\s*\S+\s+(\S+)", text):
                names.add(os.path.basename(out.strip('"')))
        if os.access(os.path.join(src, rel), os.X_OK):
            names.add(base)
    return names


def project_modules(files, src):
    """Python modules the tree provides: its .py files and packages, and the
    packages lcm-gen generates from its .lcm files."""
    names = set()
    for rel in files:
        base = os.path.basename(rel)
        if base.endswith(".py"):
            names.add(base[:-3])
            names.add(os.path.basename(os.path.dirname(rel)))  # a package folder
        if base.endswith(".lcm"):
            names |= set(re.findall(r"(?m)^\s*package\s+([\w.]+)\s*;", read(os.path.join(src, rel))))
    return {n.split(".")[0] for n in names if n}


# ----------------------------------------------------------- other files -----

def scan_markdown(text, path, col):
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        fence = re.match(r"^\s*(```+|~~~+)\s*([\w-]*)", lines[i])
        if fence:
            lang = fence.group(2).lower()
            start = i + 1
            i += 1
            while i < len(lines) and not lines[i].strip().startswith(fence.group(1)):
                i += 1
            if lang in ("", "sh", "bash", "shell", "console"):
                scan_shell("\n".join(lines[start:i]), path, start + 1, col, False)
                find_system_files("\n".join(lines[start:i]), path, start + 1, col)
            i += 1
            continue
        if re.match(r"^(    |\t)\S", lines[i]) and (i == 0 or not lines[i - 1].strip()):
            start = i
            while i < len(lines) and (lines[i].startswith(("    ", "\t")) or not lines[i].strip()):
                i += 1
            scan_shell("\n".join(lines[start:i]), path, start + 1, col, False)
            find_system_files("\n".join(lines[start:i]), path, start + 1, col)
            continue
        i += 1


def scan_launch(text, path, col):
    for n, line in enumerate(text.split("\n"), 1):
        m = re.match(r"^\s*command\s*=\s*(.*)$", line)
        if m:
            scan_shell(m.group(1), path, n, col, True)


def find_system_files(text, path, first_line, col):
    for m in SYSTEM_FILE.finditer(text):
        line = first_line + text.count("\n", 0, m.start())
        col.add("file", m.group(0), f"{path}:{line}", False)


def shebang(text):
    m = re.match(r"#!\s*(\S+)(?:\s+(\S+))?", text)
    if not m:
        return None, None
    interp = m.group(1)
    if os.path.basename(interp) == "env" and m.group(2):
        return interp, m.group(2)
    return interp, os.path.basename(interp)


def read(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read()
    except OSError:
        return ""


def scan_file(src, rel, col):
    path = os.path.join(src, rel)
    text = read(path)
    if "\0" in text[:4096]:
        return  # binary
    base = os.path.basename(rel)
    interp, kind = shebang(text)
    if interp:
        col.add("program", interp, f"{rel}:1", True)
        if os.path.basename(interp) == "env":
            _record_program(kind, f"{rel}:1", col, True, None, set())
    if not base.endswith((".md", ".cc", ".cpp", ".cxx", ".c", ".h", ".hpp")):
        find_system_files(text, rel, 1, col)  # markdown: its code blocks; C++: its literals
    if kind in ("sh", "bash", "dash") or base.endswith((".sh", ".bash")):
        scan_shell(text, rel, 1, col, True)
    elif (kind and PYTHON_NAME.match(kind)) or base.endswith(".py"):
        scan_python(text, rel, 1, col, True)
    elif base.endswith((".cc", ".cpp", ".cxx", ".c", ".h", ".hpp")):
        scan_cpp(text, rel, col)
    elif base == "CMakeLists.txt" or base.endswith(".cmake"):
        scan_cmake(text, rel, col)
    elif base.endswith(".md"):
        scan_markdown(text, rel, col)
    elif base.endswith(".launch"):
        scan_launch(text, rel, col)


def repository_files(src):
    try:
        out = subprocess.run(["git", "-C", src, "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                             capture_output=True, check=True).stdout
        files = [f for f in out.decode().split("\0") if f]
        return sorted(f for f in files if os.path.isfile(os.path.join(src, f)))
    except (OSError, subprocess.CalledProcessError):
        files = []
        for root, dirs, names in os.walk(src):
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith("build")]
            files += [os.path.relpath(os.path.join(root, n), src) for n in names]
        return sorted(files)


# --------------------------------------------------------------- Debian -----

def resolve_program(name):
    """The file a program name runs on a Debian system, or None."""
    candidates = [name] if name.startswith("/") else [os.path.join(d, name) for d in SYSTEM_PATH]
    for c in candidates:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def dpkg_variants(path):
    """The names dpkg may know a file by on a merged-/usr system, symlinks
    (alternatives) resolved first."""
    out = []
    for p in (os.path.realpath(path), path):
        out.append(p)
        for top in ("/usr/bin/", "/usr/sbin/", "/usr/lib/", "/usr/lib64/"):
            if p.startswith(top):
                out.append(p[len("/usr"):])
        for top in ("/bin/", "/sbin/", "/lib/", "/lib64/"):
            if p.startswith(top):
                out.append("/usr" + p)
    return list(dict.fromkeys(out))


def owners(paths):
    """{path: set of packages} for every path given (empty: no package),
    in as few dpkg-query calls as the argument length allows."""
    variants = {p: dpkg_variants(p) for p in paths}
    wanted = sorted({v for vs in variants.values() for v in vs})
    found = defaultdict(set)
    for k in range(0, len(wanted), 500):
        r = subprocess.run(["dpkg-query", "-S"] + wanted[k:k + 500], capture_output=True, text=True)
        for line in r.stdout.splitlines():
            if line.startswith("diversion ") or ": " not in line:
                continue
            pkgs, _, p = line.partition(": ")
            found[p].update(x.strip().split(":")[0] for x in pkgs.split(","))
    return {p: set().union(*(found.get(v, set()) for v in vs)) for p, vs in variants.items()}


def parse_relations(field_text):
    """A Depends-style field as [[alternative, ...], ...] of bare names."""
    groups = []
    for group in field_text.split(","):
        alts = [re.sub(r"[\s(\[].*$", "", a.strip()).split(":")[0] for a in group.split("|")]
        alts = [a for a in alts if a]
        if alts:
            groups.append(alts)
    return groups


class PackageGraph:
    """Installed packages' relations from the dpkg status (one call), with
    apt-cache for a package that is not installed here."""

    def __init__(self):
        r = subprocess.run(["dpkg-query", "-W", "-f",
                            "${Package}\t${Status}\t${Essential}\t${Priority}\t${Pre-Depends}\t${Depends}\t"
                            "${Recommends}\t${Suggests}\t${Provides}\n"],
                           capture_output=True, text=True, check=True)
        self.installed, self.base = set(), set()
        self.relations = {}  # package -> {"hard": [[alts]], "soft": [(kind, name)]}
        self.providers = defaultdict(set)
        for line in r.stdout.splitlines():
            f = (line.split("\t") + [""] * 9)[:9]
            pkg, status, essential, priority, pre, dep, rec, sug, prov = f
            if not status.endswith(" installed"):
                continue
            self.installed.add(pkg)
            if essential == "yes" or priority == "required":
                self.base.add(pkg)
            rel = self.relations.setdefault(pkg, {"hard": [], "soft": []})
            rel["hard"] += parse_relations(pre) + parse_relations(dep)
            rel["soft"] += [("Recommends", a[0]) for a in parse_relations(rec)]
            rel["soft"] += [("Suggests", a[0]) for a in parse_relations(sug)]
            for p in parse_relations(prov):
                self.providers[p[0]].add(pkg)

    def _from_apt(self, pkgs, recurse=False):
        """Relations of packages dpkg does not have, from apt-cache (which
        reads the dpkg status too, so it works without apt's lists); with
        recurse, of everything they depend on as well, in one call (the
        cache takes a second to load)."""
        extra = ["--recurse", "--no-recommends", "--no-suggests"] if recurse else []
        r = subprocess.run(["apt-cache", "depends", "--no-conflicts", "--no-breaks", "--no-replaces",
                            "--no-enhances"] + extra + sorted(pkgs), capture_output=True, text=True)
        current, group, last = None, None, None
        for line in r.stdout.splitlines():
            if not line.startswith(" "):
                name = line.strip()
                # a virtual package's block, or one dpkg already described
                current = None if name.startswith("<") or name in self.relations else name
                if current:
                    self.relations[current] = {"hard": [], "soft": []}
                group, last = None, None
                continue
            if current is None:
                continue
            m = re.match(r"^  (\|?)(PreDepends|Depends|Recommends|Suggests): <?([^>\s]+)>?", line)
            if m:
                more, kind, target = m.groups()
                target = target.split(":")[0]
                rel = self.relations[current]
                if kind in ("PreDepends", "Depends"):
                    if group is None:
                        group = []
                        rel["hard"].append(group)
                    group.append(target)
                    last = group
                    if not more:
                        group = None
                else:
                    rel["soft"].append((kind, target))
                    last = None
                continue
            m = re.match(r"^    (\S+)", line)
            if m and last is not None:
                self.providers[last[-1]].add(m.group(1).split(":")[0])
        for p in pkgs:
            self.relations.setdefault(p, {"hard": [], "soft": []})

    def choose(self, alts):
        """What apt installs for a group of alternatives: the first, or when
        the first is virtual, its providers (those installed here, if any)."""
        first = alts[0]
        if first in self.relations or first not in self.providers:
            return {first}
        provs = self.providers[first]
        return (provs & self.installed) or provs

    def closure(self, roots):
        """roots and everything they Depend or Pre-Depend on, recursively."""
        seen, todo = set(), set(roots)
        while todo:
            unknown = [p for p in todo if p not in self.relations]
            if unknown:
                self._from_apt(unknown, recurse=True)
            seen |= todo
            nxt = set()
            for p in todo:
                for alts in self.relations[p]["hard"]:
                    nxt |= self.choose(alts)
            todo = nxt - seen
        return seen

    def soft(self, pkg):
        if pkg not in self.relations:
            self._from_apt([pkg])
        return self.relations[pkg]["soft"]


PYTHON_FIND = r"""
import importlib.util, json, sys
out = {}
for name in sys.argv[1:]:
    try:
        spec = importlib.util.find_spec(name)
    except Exception:
        spec = None
    if spec is None:
        out[name] = None
    elif spec.origin not in (None, "built-in", "frozen", "namespace"):
        out[name] = spec.origin
    elif spec.submodule_search_locations:
        out[name] = list(spec.submodule_search_locations)[0]
    else:
        out[name] = ""
print(json.dumps(out))
"""


def python_module_files(modules):
    """{module: the file (or a namespace package's folder) /usr/bin/python3 -I
    loads it from, "" for one built into the interpreter, None when it cannot
    find it}."""
    if not modules:
        return {}
    if not os.access("/usr/bin/python3", os.X_OK):
        return {m: None for m in modules}
    r = subprocess.run(["/usr/bin/python3", "-I", "-c", PYTHON_FIND] + sorted(modules),
                       capture_output=True, text=True, cwd="/")
    try:
        return json.loads(r.stdout)
    except ValueError:
        return {m: None for m in modules}


# ----------------------------------------------------------------- main -----

def read_package_list(path):
    """[(package, [checks], line)] from install-deps's list."""
    entries = []
    for n, line in enumerate(read(path).split("\n"), 1):
        fields = line.split("#", 1)[0].split()
        if fields:
            entries.append((fields[0], fields[1:], n))
    return entries


def recurse_into_scripts(program_uses, resolved, tree_paths):
    """The programs that the shell scripts among the resolved programs run
    (xvfb-run runs xauth and Xvfb), each with the use that led there."""
    out = []
    first_use = {}  # a certain use first: a script's or a test's, not a document's
    for u in sorted(program_uses, key=lambda u: not u.sure):
        first_use.setdefault(u.name, u)
    for name, path in sorted(resolved.items()):
        if path is None or os.path.realpath(path) in tree_paths or name not in first_use:
            continue
        real = os.path.realpath(path)
        try:
            with open(real, "rb") as f:
                head = f.read(256).decode("latin-1")
        except OSError:
            continue
        _, kind = shebang(head)
        if kind not in ("sh", "bash", "dash"):
            continue
        local = Collector()
        scan_shell(read(real), real, 1, local, True)
        for u in local.uses:
            if u.kind == "program":
                u.via = first_use[name]
                out.append(u)
    return out


def main(argv):
    verbose = "--list" in argv
    argv = [a for a in argv if a != "--list"]
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    src, list_path = os.path.abspath(argv[1]), os.path.abspath(argv[2])
    list_rel = os.path.relpath(list_path, src)
    entries = read_package_list(list_path)
    if not entries:
        print(f"FAIL: {list_rel}: no packages listed")
        return 1
    if not (resolve_program("dpkg-query") and resolve_program("apt-cache")):
        print("FAIL: no dpkg-query or apt-cache: this test reads the Debian package database")
        return 1
    failures = []
    graph = PackageGraph()
    listed = [e[0] for e in entries]
    for pkg, _, n in entries:
        if pkg not in graph.installed:
            failures.append(f"{list_rel}:{n}: package {pkg} is not installed here: run scripts/install-deps first")
    listed_closure = graph.closure(listed)
    base_closure = graph.closure(graph.base)
    covered = listed_closure | base_closure

    # What the tree uses.
    files = repository_files(src)
    col = Collector()
    for rel in files:
        scan_file(src, rel, col)
    mine_programs = project_programs(files, src)
    mine_modules = project_modules(files, src)
    tree_paths = {os.path.realpath(os.path.join(src, f)) for f in files}

    program_uses = [u for u in col.uses if u.kind == "program"]
    resolved = {name: resolve_program(name) for name in {u.name for u in program_uses}}
    recursed = recurse_into_scripts(program_uses, resolved, tree_paths)
    for u in recursed:
        if u.name not in resolved:
            resolved[u.name] = resolve_program(u.name)
    program_uses += recursed

    module_uses = [u for u in col.uses if u.kind == "module" and u.name.split(".")[0] not in mine_modules]
    check_modules = [c[7:] for _, checks, _ in entries for c in checks if c.startswith("python:")]
    module_files = python_module_files({u.name for u in module_uses} | set(check_modules))
    file_uses = [u for u in col.uses if u.kind == "file" and os.path.isfile(u.name)]
    check_paths = {c if c.startswith("/") else resolve_program(c)
                   for _, checks, _ in entries for c in checks if not c.startswith("python:")}
    own = owners({p for p in resolved.values() if p} | {f for f in module_files.values() if f}
                 | {u.name for u in file_uses} | {p for p in check_paths if p and os.path.exists(p)})
    for u in program_uses:
        if u.via is not None:
            u.via_package = ", ".join(sorted(own.get(resolved.get(u.via.name), set()))) or "no package"

    def describe(use):
        if use.via is None:
            return use.where
        return f"{describe(use.via)} -> {use.via.name} (package {use.via_package}) at {use.where}"

    def sites(us):
        us = list({describe(u): u for u in us}.values())
        more = f" (and {len(us) - 3} more)" if len(us) > 3 else ""
        return "; ".join(describe(u) for u in us[:3]) + more

    def grouped(uses):
        by = defaultdict(list)
        for u in uses:
            by[u.name].append(u)
        return sorted(by.items())

    def uncovered(what, name, target, pkgs, us):
        if not pkgs:
            failures.append(f"{what} {name} ({target}) comes from no Debian package, so a fresh machine lacks "
                            f"it; used at {sites(us)}; add the package that provides it to {list_rel}")
        elif not pkgs & covered:
            failures.append(f"{what} {name} ({target}, package {', '.join(sorted(pkgs))}) is not installed by "
                            f"scripts/install-deps: not in {list_rel}, not a hard dependency of a package there, "
                            f"not in the base system; used at {sites(us)}; add {sorted(pkgs)[0]} to {list_rel}")
        return bool(pkgs & covered)

    report = []  # with --list: every use and its verdict
    for name, us in grouped(program_uses):
        path = resolved.get(name)
        sure = [u for u in us if u.sure]
        if path is None:
            if name in mine_programs or name in EXPECTED_MISSING or not sure:
                report.append(f"  skip  {name}: " + ("built by the project" if name in mine_programs else
                                                    EXPECTED_MISSING.get(name, "not a program here")))
                continue
            hints = [(k, t) for pkg in sure[0].via_package.split(", ") if sure[0].via is not None
                     for k, t in graph.soft(pkg) if t == name]
            how = (" or ".join(f"install package {t} ({sure[0].via_package} only {k} it)" for k, t in hints)
                   if hints else f"find its package (apt-file search bin/{name}) and add it to {list_rel}")
            failures.append(f"program {name} is not installed; used at {sites(sure)}; {how}")
            continue
        ok = uncovered("program", name, path, own.get(path, set()), us)
        report.append(f"  {'ok' if ok else 'FAIL':4}  {name} -> {path} ({', '.join(sorted(own.get(path, set())))})"
                      f" at {sites(us)}")

    for name, us in grouped(module_uses):
        f = module_files.get(name)
        sure = [u for u in us if u.sure]
        if f is None:
            if sure:
                failures.append(f"python module {name} cannot be imported by /usr/bin/python3 -I; used at "
                                f"{sites(sure)}; add the python3-* package that provides it to {list_rel}")
            continue
        if f == "":
            report.append(f"  ok    python {name}: built into the interpreter")
            continue
        ok = uncovered("python module", name, f, own.get(f, set()), us)
        report.append(f"  {'ok' if ok else 'FAIL':4}  python {name} -> {f} ({', '.join(sorted(own.get(f, set())))})")

    for name, us in grouped(file_uses):
        if own.get(name):
            ok = uncovered("file", name, name, own[name], us)
            report.append(f"  {'ok' if ok else 'FAIL':4}  file {name} ({', '.join(sorted(own[name]))})")

    # The list's own checks: each comes from its package (or what it depends on).
    for pkg, checks, n in entries:
        mine = graph.closure([pkg])
        for check in checks:
            if check.startswith("python:"):
                f = module_files.get(check[7:])
                if f is None:
                    failures.append(f"{list_rel}:{n}: /usr/bin/python3 cannot import {check[7:]}; install "
                                    f"package {pkg} (scripts/install-deps)")
                elif f and not own.get(f, set()) & mine:
                    failures.append(f"{list_rel}:{n}: python module {check[7:]} comes from "
                                    f"{', '.join(sorted(own.get(f, set()))) or 'no package'}, not from {pkg}")
                continue
            path = check if check.startswith("/") else resolve_program(check)
            if path is None or not os.path.exists(path):
                failures.append(f"{list_rel}:{n}: {check} not found; install package {pkg} (scripts/install-deps)")
                continue
            pkgs = own.get(path, set())
            if check.startswith("/") and not pkgs:
                continue  # made by a maintainer script (ca-certificates.crt): that it exists is enough
            if not pkgs & mine:
                failures.append(f"{list_rel}:{n}: {check} ({path}) comes from "
                                f"{', '.join(sorted(pkgs)) or 'no package'}, not from {pkg} or its dependencies")

    if verbose:
        print("\n".join(report))
    if failures:
        for f in failures:
            print("FAIL: " + f)
        print(f"{len(failures)} problem(s): scripts/install-deps leaves a fresh Debian bookworm without "
              f"something the tree uses")
        return 1
    checked = sum(1 for r in report if not r.startswith("  skip"))
    print(f"ok: {len(files)} files scanned; the {checked} programs, Python modules and system files they "
          f"use all come from the {len(listed)} packages of {list_rel} ({len(listed_closure)} with their hard "
          f"dependencies) or the base system ({len(base_closure)} packages)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

"""Password rules (OWASP ASVS level 1) and the bounded pool the argon2 hashes run in.

Rules, in the order they are checked (the first broken one is reported by its code):

``length``
    12–256 characters (any characters, spaces included; nothing is truncated).
``whitespace``
    not only white space.
``user_id``
    does not contain the student id / user name (ids of 3 or more characters).
``common``
    not on the bundled list of common and leaked passwords (``common_passwords.txt``),
    compared without case, spaces, surrounding digits and symbols or "l33t" spellings:
    ``Password 2024!`` and ``p@ssw0rd123`` are both ``password``.
``pattern``
    not a simple pattern: three or fewer distinct characters, a short unit repeated
    (``qwerqwerqwer``), or mostly a run of neighbouring keys, an alphabet or digit
    sequence or repeats (``1qaz2wsx3edc``, ``abcdefghijkl``, ``987654321098``).

Hashing: each argon2id hash takes 64 MiB and some 0.1 s of CPU. Starlette runs sync routes
on 40 threads, so a burst of logins could run 40 hashes at once (2.5 GiB, the event loop
starved). :data:`GATE` admits :data:`HASH_CONCURRENCY` hashes at once and lets at most
:data:`HASH_MAX_WAITING` more wait; the rest are refused at once (:class:`HashBusyError`,
answered ``503`` with ``Retry-After``) instead of queueing without bound.

``python -m app.services.passwords`` writes ``common_passwords.txt`` again (no network: the
list is built from the well-known roots below, with the suffixes people add to them).
"""

from __future__ import annotations

import functools
import re
import threading
import unicodedata
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

MIN_PASSWORD = 12
MAX_PASSWORD = 256
COMMON_FILE = Path(__file__).with_name("common_passwords.txt")

#: argon2 hashes running at once, and how many more may wait for a slot
HASH_CONCURRENCY = 2
HASH_MAX_WAITING = 16
#: longest wait for a slot (seconds) before the request is refused as busy
HASH_WAIT_TIMEOUT = 10.0

T = TypeVar("T")

MESSAGES = {
    "length": f"password must have {MIN_PASSWORD}–{MAX_PASSWORD} characters",
    "whitespace": "password must not be only spaces",
    "user_id": "password must not contain the student id / user name",
    "common": "this password is on the list of common or leaked passwords; choose another",
    "pattern": "password is a simple pattern (repeated characters, a sequence or keys next "
               "to each other on the keyboard); choose another",
    "reuse": "the new password must differ from the current one",
}


class PasswordRuleError(ValueError):
    """A password that breaks a rule; ``rule`` is its code (see the module docstring)."""

    def __init__(self, rule: str):
        super().__init__(MESSAGES[rule])
        self.rule = rule


# --------------------------------------------------------------------------------------------
# rules
# --------------------------------------------------------------------------------------------

# the "l33t" spellings people use to pass naive checks, mapped back to letters
_LEET = str.maketrans({"@": "a", "4": "a", "8": "b", "3": "e", "1": "i", "!": "i", "0": "o",
                       "$": "s", "5": "s", "7": "t", "+": "t", "9": "g", "2": "z"})
_KEY_ROWS = ("1234567890-=", "qwertyuiop[]", "asdfghjkl;'", "zxcvbnm,./")


def _compact(password: str) -> str:
    """NFKC, case folded, without white space: the form every rule compares."""
    return re.sub(r"\s+", "", unicodedata.normalize("NFKC", password).casefold())


def preload() -> None:
    """Read the bundled list and the keyboard map now (the app does at startup, in a
    thread): read lazily, the first registration would parse them on the event loop's
    time (a 0.27 s stall of everything else, measured by bench/bench_attacks.py)."""
    common_passwords()
    _key_neighbours()


@functools.cache
def common_passwords() -> frozenset[str]:
    """The bundled list (lines of ``common_passwords.txt``, ``#`` comments skipped)."""
    lines = COMMON_FILE.read_text(encoding="utf-8").splitlines()
    return frozenset(_compact(x) for x in lines if x.strip() and not x.startswith("#"))


_LEADING = re.compile(r"^[\W\d_]+")
_TRAILING = re.compile(r"[\W\d_]+$")


def _cores(compact: str) -> Iterator[str]:
    """The password and what is left of it without leading and/or trailing digits and
    symbols, as typed and with l33t spellings undone (after the cut: ``2024`` at the end
    is a year, not ``zoza``)."""
    yield compact
    for cut in (compact, _TRAILING.sub("", compact), _LEADING.sub("", compact),
                _LEADING.sub("", _TRAILING.sub("", compact))):
        for s in (cut, cut.translate(_LEET)):
            core = _LEADING.sub("", _TRAILING.sub("", s))
            if core:
                yield core


def _is_common(compact: str) -> bool:
    common = common_passwords()
    if any(c in common for c in _cores(compact)):
        return True
    unit = _period(compact)
    return unit is not None and any(c in common for c in _cores(unit))


def _period(s: str) -> str | None:
    """The shortest unit that ``s`` repeats at least twice (a partial last copy allowed)."""
    for p in range(1, len(s) // 2 + 1):
        if all(s[i] == s[i - p] for i in range(p, len(s))):
            return s[:p]
    return None


@functools.cache
def _key_neighbours() -> dict[str, frozenset[str]]:
    """Keys next to each key on a QWERTY (and JIS: same letters) keyboard."""
    pos = {ch: (r, c) for r, row in enumerate(_KEY_ROWS) for c, ch in enumerate(row)}
    out: dict[str, set[str]] = {ch: set() for ch in pos}
    for ch, (r, c) in pos.items():
        # staggered rows: the row above is shifted left by half a key, the row below right
        for dr, dc in ((0, -1), (0, 1), (-1, 0), (-1, 1), (1, -1), (1, 0)):
            rr, cc = r + dr, c + dc
            if 0 <= rr < len(_KEY_ROWS) and 0 <= cc < len(_KEY_ROWS[rr]):
                out[ch].add(_KEY_ROWS[rr][cc])
    return {k: frozenset(v) for k, v in out.items()}


def _predictable(a: str, b: str) -> bool:
    """Whether ``b`` typed after ``a`` is a repeat, a sequence step or a neighbouring key."""
    if a == b or abs(ord(a) - ord(b)) == 1:
        return True
    if {a, b} == {"9", "0"}:  # 7890 / 0987: digits wrap around on the keyboard
        return True
    return b in _key_neighbours().get(a, ())


def _is_pattern(compact: str) -> bool:
    if len(set(compact)) <= 3:
        return True
    unit = _period(compact)
    if unit is not None and len(unit) <= 6:
        return True
    steps = [_predictable(a, b) for a, b in zip(compact, compact[1:], strict=False)]
    return bool(steps) and sum(steps) >= 0.75 * len(steps)


def password_problem(password: str, user_id: str = "") -> str | None:
    """The code of the first rule ``password`` breaks, or None if it is acceptable.

    Parameters
    ----------
    password : str
        As typed (it is hashed as given; the rules compare a normalised form).
    user_id : str
        The normalised student id / user name of the account, if known.
    """
    if not MIN_PASSWORD <= len(password) <= MAX_PASSWORD:
        return "length"
    if not password.strip():
        return "whitespace"
    compact = _compact(password)
    uid = _compact(user_id)
    if len(uid) >= 3 and (uid in compact or uid in compact[::-1]):
        return "user_id"
    if _is_common(compact):
        return "common"
    if _is_pattern(compact):
        return "pattern"
    return None


def check_password(password: str, user_id: str = "") -> None:
    """Raise :class:`PasswordRuleError` naming the first rule ``password`` breaks."""
    rule = password_problem(password, user_id)
    if rule is not None:
        raise PasswordRuleError(rule)


# --------------------------------------------------------------------------------------------
# bounded hashing
# --------------------------------------------------------------------------------------------


class HashBusyError(Exception):
    """Too many password hashes running and waiting: refused without waiting."""


class HashGate:
    """At most ``concurrency`` hashes at once; at most ``max_waiting`` callers wait.

    The hash runs in the caller's thread (a Starlette worker thread for the sync auth
    routes: off the event loop; argon2-cffi releases the GIL while hashing). A semaphore
    rather than a second thread pool: the caller blocks anyway, and a pool would only add
    threads. ``active``/``peak`` count the hashes running (for tests and monitoring).

    Parameters
    ----------
    concurrency : int
        Hashes running at once.
    max_waiting : int
        Callers allowed to wait for a slot; one more is refused at once.
    timeout : float
        Longest wait for a slot in seconds, then :class:`HashBusyError`.
    """

    def __init__(self, concurrency: int = HASH_CONCURRENCY, max_waiting: int = HASH_MAX_WAITING,
                 timeout: float = HASH_WAIT_TIMEOUT):
        self.concurrency = concurrency
        self.max_waiting = max_waiting
        self.timeout = timeout
        self._slots = threading.BoundedSemaphore(concurrency)
        self._lock = threading.Lock()
        self.waiting = 0
        self.active = 0
        self.peak = 0
        self.refused = 0

    @contextmanager
    def slot(self) -> Iterator[None]:
        """Hold one of the slots; :class:`HashBusyError` when the queue is full or too slow."""
        with self._lock:
            if self.waiting >= self.max_waiting:
                self.refused += 1
                raise HashBusyError
            self.waiting += 1
        try:
            got = self._slots.acquire(timeout=self.timeout)
        finally:
            with self._lock:
                self.waiting -= 1
        if not got:
            with self._lock:
                self.refused += 1
            raise HashBusyError
        with self._lock:
            self.active += 1
            self.peak = max(self.peak, self.active)
        try:
            yield
        finally:
            with self._lock:
                self.active -= 1
            self._slots.release()

    def run(self, fn: Callable[..., T], *args: object) -> T:
        """``fn(*args)`` inside a slot."""
        with self.slot():
            return fn(*args)


GATE = HashGate()


# --------------------------------------------------------------------------------------------
# the bundled list
# --------------------------------------------------------------------------------------------

# roots of the most common passwords of the public leak lists (RockYou, the yearly "worst
# passwords" lists, Japanese services), plus words of this service and course
_ROOTS = """
password passwort passw0rd pass passwd qwerty qwertz azerty qwertyuiop asdf asdfgh asdfghjkl
zxcvbnm letmein welcome hello iloveyou iloveu loveyou trustno1 admin administrator root
login master dragon monkey shadow sunshine princess football baseball basketball soccer
hockey superman batman spiderman starwars pokemon pikachu naruto doraemon totoro sakura
tokyo osaka kyoto nagoya yokohama nihon nippon japan samurai ninja sushi ramen anime
hello kitty hellokitty whatever freedom secret access flower summer winter spring autumn
michael jordan jennifer hunter ranger buster charlie thomas robert daniel andrew george
jessica ashley amanda joshua matthew anthony william harley killer computer internet
google yahoo facebook twitter instagram youtube apple samsung nintendo playstation
minecraft fortnite chocolate cookie banana orange lemon cherry strawberry pepper ginger
maggie bailey lucky sophie tigger daisy coffee money dollar golden silver diamond
purple yellow blue red green black white rainbow angel heaven forever family friends
mother father sister brother baby honey darling sweet sweetie lovely beautiful
cheese butter pizza hamburger mustang ferrari porsche mercedes toyota honda nissan
liverpool arsenal chelsea barcelona madrid juventus united yankees lakers giants
matrix merlin wizard phoenix falcon eagle tiger lion wolf bear shark dolphin panda
qazwsx zaq12wsx 1qaz2wsx qweasd qweasdzxc asdzxc zxcasd abc abcd abcde abcdef
test tester testing guest user default changeme temp temporary system server
student students teacher school college university campus class course lecture
seigyo seigyokougaku controllab control engineering controlengineering pid
feedback transfer function transferfunction laplace nyquist bode matlab simulink
arduino python javascript java linux windows ubuntu
aishiteru daisuki arigatou ohayou konnichiwa sayonara kawaii genki
"""

_FAMOUS = """
correcthorsebatterystaple iloveyouforever iloveyousomuch letmeinplease
welcometothejungle passwordpassword qwertyqwerty iloveyoubaby thisismypassword
mypasswordis changemenow pleaseletmein opensesame supersecret topsecret
abcdefghijklmnopqrstuvwxyz abcdefghijkl abc123abc123 qwerty123456 qwertyuiop123
1q2w3e4r5t6y 1q2w3e4r5t6y7u 1qaz2wsx3edc 1qazxsw23edc zaq12wsxcde3 q1w2e3r4t5y6
123qweasdzxc qweasdzxc123 asdfghjkl123 zxcvbnm12345 1234qwerasdf qwer1234asdf
password123456 administrator1 administrator123 controllab123 control-lab
"""

_SUFFIXES = ("", "1", "12", "123", "1234", "12345", "123456", "1234567", "12345678", "!",
             "1!", "123!", "01", "007", "2023", "2024", "2025", "2026")


def generate_common_list() -> list[str]:
    """The entries of ``common_passwords.txt``: the roots, the famous long ones, and the
    roots (and doubled roots) with the suffixes people add to reach a length rule — only
    those of 12 or more characters: shorter ones are refused by length already. (The check
    also strips such suffixes itself; the listed forms document what it refuses.)"""
    roots = sorted(set(_ROOTS.split()))
    out = set(roots) | set(_FAMOUS.split())
    for r in roots:
        for word in (r, r + r):
            for suffix in _SUFFIXES:
                if len(word + suffix) >= MIN_PASSWORD:
                    out.add(word + suffix)
    return sorted(out)


def write_common_list(path: Path = COMMON_FILE) -> int:
    """Write the list to ``path``; returns the number of entries."""
    entries = generate_common_list()
    header = ("# Common and leaked passwords refused by app/services/passwords.py.\n"
              "# Generated by `python -m app.services.passwords`; compared without case,\n"
              "# spaces, surrounding digits/symbols and l33t spellings.\n")
    path.write_text(header + "\n".join(entries) + "\n", encoding="utf-8")
    return len(entries)


if __name__ == "__main__":  # pragma: no cover - regenerates the bundled file
    print(f"{write_common_list()} entries written to {COMMON_FILE}")

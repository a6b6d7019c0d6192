"""A private place for one worker (a root grader on Linux): a user of its own and a
folder only that user may enter.

Two grades on one machine, two suites of tests, the submissions of ``batch -j``: each
worker gets a user id no one else is using (held with a lock for the grade's life), so
that its processes, its process limit and its files are its own. When the grade ends,
every process of that user is killed and every file it left in the shared temporary
folders removed; a slot whose grader died (killed on a timeout) is cleaned by the next
grader that takes it, or by :func:`reclaim`.

The folder (``rlgrade-UID-*`` in the temporary folder, root's, group the slot's user,
mode 0750) holds ``agent/NAME`` (the submission's copy), ``runtime/`` (the framework's
copy the worker imports) and ``tmp/``, the only place in it the worker may write. The
copy of the submission is made by root with care: symbolic links, devices and other
files that are not regular are left out (never followed), and sizes and counts are
bounded.

Where a user of its own cannot be had (not Linux, not root, no lock folder), the worker
runs as ``nobody`` in a folder of the same shape, shared with other graders' workers.
"""

from __future__ import annotations

import os
import shutil
import stat
import sys
import tempfile

# User ids tried, in order: a block far above any real user's, where the user namespace
# maps it, else one below the systemd dynamic users (61184-65519) for 16-bit maps.
UID_BLOCKS = ((1_795_162_112, 1 << 20), (60_000, 1000))
LOCK_FOLDERS = ("/run/rlgrade", os.path.join(tempfile.gettempdir(), "rlgrade-locks-0"))
PREFIX = "rlgrade-"

# The bounds of a submission's copy.
MAX_FILES = 500
MAX_FILE_BYTES = 16 << 20
MAX_TOTAL_BYTES = 64 << 20
MAX_DEPTH = 8
SKIPPED_NAMES = ("__pycache__",)


class Slot:
    """A worker's user and folder. (A plain class: a dataclass would cost the grader's
    start, before its worker starts, the import of inspect.)"""

    def __init__(
        self,
        uid: int,
        gid: int,
        folder: str,
        private: bool,
        lock_folder: str = "",
        _lock: int | None = None,
        _lock_path: str = "",
        files_left: bool = False,
    ):
        self.uid = uid
        self.gid = gid
        self.folder = folder  # root's, group gid, 0750
        self.private = private  # a user of its own (False: the shared ``nobody``)
        self.skipped: list[str] = []  # what the submission's copy left out
        self.lock_folder = lock_folder  # root's alone, where a private slot's lock lives
        self._lock = _lock
        self._lock_path = _lock_path
        # Files an earlier holder of the user id may have left (before a reboot), not yet
        # removed: :meth:`remove_files_left` does, before any agent code runs.
        self.files_left = files_left

    def remove_files_left(self) -> None:
        """Remove what an earlier holder of this user id left in the temporary folders.
        The grader calls it once its worker has started (the worker boots meanwhile,
        running framework code only) and before it sends the first request."""
        if self.files_left:
            self.files_left = False
            clean_user(self.uid, stopped=True, keep=self.folder)

    @property
    def tmp(self) -> str:
        return os.path.join(self.folder, "tmp")

    def close(self, stopped: bool = False) -> None:
        """End everything of this slot: its processes (a private user's, all of them;
        ``stopped``: the caller has just stopped them), its files in the temporary
        folders, its folder (closed to every user but root at once, removed by a
        process of its own: :func:`remove_later`); then free the user id."""
        if self.private:
            clean_user(self.uid, stopped=stopped, keep=self.folder)
        remove_later(self.folder)
        lock, self._lock = self._lock, None
        if lock is not None:
            _unlock(self._lock_path, lock)


def take(fallback_user: str = "nobody") -> Slot | None:
    """A slot for a worker of a root grader: a user of its own where it can be had, else
    ``fallback_user``; None when there is no such user either."""
    private = _take_private()
    files_left = False
    if private is not None:
        uid, lock_path, lock, files_left = private
        gid = uid
        lock_folder = os.path.dirname(lock_path)
    else:
        import pwd

        try:
            entry = pwd.getpwnam(fallback_user)
        except KeyError:
            return None
        uid, gid, lock_path, lock = entry.pw_uid, entry.pw_gid, "", None
        lock_folder = ""
    folder = tempfile.mkdtemp(prefix=f"{PREFIX}{uid}-")
    os.chown(folder, 0, gid)
    os.chmod(folder, 0o750)
    tmp = os.path.join(folder, "tmp")
    os.mkdir(tmp, 0o700)
    os.chown(tmp, uid, gid)
    return Slot(
        uid,
        gid,
        folder,
        private=private is not None,
        lock_folder=lock_folder,
        _lock=lock,
        _lock_path=lock_path,
        files_left=files_left,
    )


def _take_private():
    """``(uid, lock path, lock descriptor, files left)`` of a user id no one holds, or
    None; ``files left``: what the id's earlier holders may have left in the temporary
    folders is still to be removed (:meth:`Slot.remove_files_left`)."""
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        return None
    folder = _lock_folder()
    if folder is None:
        return None
    for tries, uid in enumerate(_candidates()):
        if tries >= 200:
            return None
        path = os.path.join(folder, str(uid))
        fresh = _create_new(path)
        lock = _lock(path, create=True)
        if lock is None:
            continue
        if _known_id(uid):
            _unlock(path, lock)
            continue
        # A lock file left: its grader may have died and left processes and files, all
        # removed now. A new one says no grader of this boot held the id (the lock folder
        # is on /run), but files in /tmp or /var/tmp outlive a reboot: they are removed
        # once the worker has started, before agent code runs (design note 92).
        if not fresh:
            clean_user(uid)
        return uid, path, lock, fresh
    return None


def _create_new(path: str) -> bool:
    """Whether ``path`` did not exist and is now created, empty. A holder cleans its user's
    processes and files before it removes its lock file, and a grader that dies leaves
    its file behind, so a user id whose file did not exist has nothing left to clean
    (that cleaning, a look at every process and temporary folder, costs a grade's start
    several milliseconds)."""
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        os.close(os.open(path, flags, 0o600))
    except OSError:
        return False
    return True


def _lock(path: str, create: bool) -> int | None:
    """A descriptor holding the flock on ``path``, or None (held by another grader, or
    gone). A holder removes its file when it lets go, so the lock is checked to be on
    the file that ``path`` still names."""
    import fcntl

    flags = os.O_RDWR | os.O_NOFOLLOW | (os.O_CREAT if create else 0)
    try:
        fd = os.open(path, flags, 0o600)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        if os.fstat(fd).st_ino == os.stat(path, follow_symlinks=False).st_ino:
            return fd
    except OSError:
        pass
    os.close(fd)
    return None


def _unlock(path: str, fd: int) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass
    os.close(fd)


def _lock_folder() -> str | None:
    """A folder for the locks that only root may write (created if missing)."""
    for folder in LOCK_FOLDERS:
        try:
            os.makedirs(folder, mode=0o700, exist_ok=True)
            info = os.lstat(folder)
        except OSError:
            continue
        if stat.S_ISDIR(info.st_mode) and info.st_uid == 0 and not info.st_mode & 0o022:
            return folder
    return None


def _candidates():
    """User ids to try, from a random place in the first block the namespace maps (so
    that graders in separate containers on one host, which share user ids but not
    /run, seldom meet)."""
    ranges = _mapped_ranges()
    for start, count in UID_BLOCKS:
        if any(low <= start and start + count <= high for low, high in ranges):
            offset = int.from_bytes(os.urandom(4), "big") % count
            for index in range(count):
                yield start + (offset + index) % count
            return


def _mapped_ranges() -> list[tuple[int, int]]:
    """The user ids (and group ids) this user namespace maps: ``[(low, high)]``."""
    found = None
    for name in ("uid_map", "gid_map"):
        try:
            with open(f"/proc/self/{name}", encoding="ascii") as handle:
                rows = [line.split() for line in handle if line.strip()]
        except OSError:
            return []
        ranges = [(int(inside), int(inside) + int(count)) for inside, _outside, count in rows]
        found = ranges if found is None else _overlap(found, ranges)
    return found or []


def _overlap(first, second):
    return [(max(a, c), min(b, d)) for a, b in first for c, d in second if max(a, c) < min(b, d)]


def _known_id(uid: int) -> bool:
    """Whether a user or a group of this id exists (then it is someone's, not ours)."""
    import grp
    import pwd

    for lookup in (pwd.getpwuid, grp.getgrgid):
        try:
            lookup(uid)
            return True
        except KeyError:
            pass
    return False


def reclaim() -> int:
    """Clean every slot that no grader holds (a grader killed on a timeout leaves its
    slot's processes and files behind): the number of processes ended."""
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        return 0
    folder = _lock_folder()
    if folder is None:
        return 0
    ended = 0
    for uid in sorted(_slot_users() | _slot_folders()):
        path = os.path.join(folder, str(uid))
        lock = _lock(path, create=True)
        if lock is None:
            continue  # held: a grade is using it
        try:
            ended += clean_user(uid)
        finally:
            _unlock(path, lock)
    return ended


def _in_blocks(uid: int) -> bool:
    return any(start <= uid < start + count for start, count in UID_BLOCKS)


def _slot_users() -> set[int]:
    from autograder.sandbox import isolation

    return {uid for ids in isolation.process_users().values() for uid in ids if _in_blocks(uid)}


def _slot_folders() -> set[int]:
    found = set()
    for entry in _scan(tempfile.gettempdir()):
        if entry.name.startswith(PREFIX):
            number = entry.name[len(PREFIX) :].split("-", 1)[0]
            if number.isdigit() and _in_blocks(int(number)):
                found.add(int(number))
    return found


def clean_user(uid: int, stopped: bool = False, keep: str = "") -> int:
    """Kill every process of ``uid`` (``stopped``: the caller just did) and remove what it
    left in the temporary folders (and slot folders named after it but ``keep``); the
    number of processes killed."""
    from autograder.sandbox import isolation

    killed = 0 if stopped else isolation.stop_user(uid)
    remove_files_of(uid)
    for entry in _scan(tempfile.gettempdir()):
        if entry.name.startswith(f"{PREFIX}{uid}-") and entry.path != keep:
            shutil.rmtree(entry.path, ignore_errors=True)
    return killed


RM = "/bin/rm"
_removers: list[int] = []  # the removing processes not yet reaped


def remove_later(folder: str) -> None:
    """Remove ``folder`` without waiting: closed to every user but root now (``chmod
    0700``: what is in it is nobody else's to reach from here on), then removed by an
    ``rm -rf`` of its own, which the grader does not wait for (on this machine's disk a
    folder takes 4 ms to remove, a slot's four folders a sixth of a small grade; design
    note 92). Without ``rm`` (not Linux) it is removed here."""
    _reap_removers()
    try:
        os.chmod(folder, 0o700)  # root's own folder, in a sticky one: not replaced
    except OSError:
        if not os.path.lexists(folder):
            return
    if sys.platform.startswith("linux") and os.path.exists(RM) and hasattr(os, "posix_spawn"):
        null = [(os.POSIX_SPAWN_OPEN, fd, os.devnull, os.O_RDWR, 0) for fd in (0, 1, 2)]
        try:
            pid = os.posix_spawn(RM, [RM, "-rf", "--", folder], {}, file_actions=null, setsid=True)
        except OSError:
            pass
        else:
            _removers.append(pid)
            return
    shutil.rmtree(folder, ignore_errors=True)


def _reap_removers() -> None:
    for pid in list(_removers):
        try:
            done, _status = os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            done = pid
        if done:
            _removers.remove(pid)


TEMP_FOLDERS = ("/tmp", "/var/tmp", "/dev/shm", "/run/lock", "/dev/mqueue")


def remove_files_of(uid: int) -> None:
    """Remove every file and folder ``uid`` owns in the folders every user may write
    (and in folders below them that every user may write), never following a link."""
    roots = {os.path.realpath(path) for path in (*TEMP_FOLDERS, tempfile.gettempdir())}
    for root in sorted(roots):
        _remove_in(root, uid, depth=3)


def _remove_in(folder: str, uid: int, depth: int) -> None:
    for entry in _scan(folder):
        try:
            info = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if info.st_uid == uid:
            if stat.S_ISDIR(info.st_mode):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                try:
                    os.unlink(entry.path)
                except OSError:
                    pass
        elif stat.S_ISDIR(info.st_mode) and info.st_mode & 0o002 and depth > 1:
            _remove_in(entry.path, uid, depth - 1)


def _scan(folder: str) -> list:
    try:
        with os.scandir(folder) as entries:
            return list(entries)
    except OSError:
        return []


# -- the submission's copy -------------------------------------------------------------
def readable_folder(path: str) -> None:
    """A new folder the worker's user can list, whatever the umask (077 would make it
    root's alone, and a correct submission would score 0 as "file not found")."""
    os.mkdir(path, 0o755)
    os.chmod(path, 0o755)


def copy_submission(source: str, target: str) -> list[str]:
    """Copy the agent folder ``source`` to ``target`` as root without trusting it: every
    folder and file opened without following links, only folders and regular files
    copied, sizes and counts bounded. Returns what was left out, one phrase each."""
    skipped: list[str] = []
    budget = {"files": MAX_FILES, "bytes": MAX_TOTAL_BYTES}
    flags = os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_NOFOLLOW", 0)
    top = os.open(source, flags)
    try:
        readable_folder(target)
        _copy_folder(top, target, "", 0, budget, skipped)
    finally:
        os.close(top)
    return skipped


def _copy_folder(fd: int, target: str, shown: str, depth: int, budget, skipped) -> None:
    nofollow = getattr(os, "O_NOFOLLOW", 0)
    for name in sorted(os.listdir(fd)):
        where = f"{shown}{name}"
        if name in SKIPPED_NAMES or name.endswith(".pyc"):
            continue
        try:
            info = os.stat(name, dir_fd=fd, follow_symlinks=False)
        except OSError:
            continue
        if stat.S_ISDIR(info.st_mode):
            if depth + 1 >= MAX_DEPTH:
                skipped.append(f"{where}/ (folders nested deeper than {MAX_DEPTH})")
                continue
            try:
                inner = os.open(name, os.O_RDONLY | os.O_DIRECTORY | nofollow, dir_fd=fd)
            except OSError:
                skipped.append(f"{where}/ (cannot be opened)")
                continue
            try:
                readable_folder(os.path.join(target, name))
                _copy_folder(
                    inner, os.path.join(target, name), where + "/", depth + 1, budget, skipped
                )
            finally:
                os.close(inner)
        elif stat.S_ISREG(info.st_mode):
            _copy_file(fd, name, os.path.join(target, name), where, budget, skipped)
        else:
            skipped.append(f"{where} ({_what(info.st_mode)})")


def _copy_file(fd: int, name: str, target: str, where: str, budget, skipped) -> None:
    if budget["files"] <= 0:
        skipped.append(f"{where} (more than {MAX_FILES} files)")
        return
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        source = os.open(name, flags, dir_fd=fd)
    except OSError:
        skipped.append(f"{where} (cannot be opened)")
        return
    try:
        info = os.fstat(source)
        if not stat.S_ISREG(info.st_mode):  # it changed since we looked
            skipped.append(f"{where} ({_what(info.st_mode)})")
            return
        if info.st_size > MAX_FILE_BYTES or info.st_size > budget["bytes"]:
            skipped.append(f"{where} (larger than {MAX_FILE_BYTES >> 20} MB or the room left)")
            return
        data = b""
        while len(data) <= info.st_size:  # never more than it said it holds
            chunk = os.read(source, min(1 << 20, info.st_size + 1 - len(data)))
            if not chunk:
                break
            data += chunk
        data = data[: info.st_size]
    finally:
        os.close(source)
    budget["files"] -= 1
    budget["bytes"] -= len(data)
    with open(target, "xb") as handle:
        handle.write(data)
    os.chmod(target, 0o644)


def _what(mode: int) -> str:
    if stat.S_ISLNK(mode):
        return "a symbolic link, not followed"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"

"""The output rule for armd's Python tools (armd-report, armd-sweep, the plot scripts):
the same promises as armd's log directory (src/runtime/log_dir.cpp, input_file.cpp),
described once in docs/config.md section 15 ("Where armd and its tools write").

A tool writes only
  - files it creates (a temporary file made with O_CREAT | O_EXCL | O_NOFOLLOW in the
    target's directory, then renamed into place), and
  - files that the directory's tool manifest (DERIVED_MANIFEST) records as written by a
    tool and that are unchanged since (same inode, size and modification time).
It never follows a symbolic link at the target, never writes onto a file it did not write
(so never onto a run's outputs or inputs: summary.json, control.csv, a params.load file),
never writes a name armd itself writes (ARMD_OUTPUT_NAMES), and never enters a directory it
did not create unless the directory holds its manifest (make_directory).

Every refusal raises OutputError with a message naming the file; the tools exit 2 with it
(README, "Exit codes of the tools"). Only the Python standard library is used.
"""
import errno
import json
import os
import stat
import threading

DERIVED_MANIFEST = ".armd-derived.json"   # per directory: {"files": {name: {inode, size, mtime_ns, tool[, growing]}}}
MAX_MANIFEST_BYTES = 4 << 20              # a tool manifest larger than this is not one of ours
# The names armd writes into a log directory (include/armd/runtime/log_dir.hpp kOutputNames,
# its manifest, previous/): never a tool's target, present or not.
ARMD_OUTPUT_NAMES = ("control.csv", "params.csv", "summary.json", "effective_config.yaml",
                     "learned_params.yaml", "learned_params_at_fault.yaml", "fault_ring.csv",
                     ".armd-manifest", "previous", DERIVED_MANIFEST)
ARMD_RESERVED_PREFIXES = (".armd-reserve-", ".armd-tmp-")

_lock = threading.Lock()


class OutputError(Exception):
    """A target the output rule refuses; the message names the file and why."""


def _stamp(st):
    return {"inode": st.st_ino, "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _unchanged(record, st):
    """The file is what the record says the tool left: the same stamp, or for a file still
    being written when the record was made ("growing": a stream whose tool may have died
    before closing it) the same inode and at least the recorded size (armd's own rule for
    its growing CSVs, log_dir.cpp matchesManifest)."""
    if record.get("growing") is True:
        return record.get("inode") == st.st_ino and isinstance(record.get("size"), int) and \
            st.st_size >= record["size"]
    return {k: record.get(k) for k in ("inode", "size", "mtime_ns")} == _stamp(st)


def read_manifest(directory):
    """{name: record} of the tool manifest in directory ({} without one). A manifest that is
    not a regular file or not ours is refused (OutputError)."""
    path = os.path.join(directory, DERIVED_MANIFEST)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        return {}
    except OSError as err:
        raise OutputError(f"{path}: cannot open the tools' manifest: {err.strerror}") from err
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_MANIFEST_BYTES:
            raise OutputError(f"{path}: not a tools' manifest (a regular file of at most "
                              f"{MAX_MANIFEST_BYTES} bytes)")
        text = f.read()
    try:
        files = json.loads(text.decode("utf-8"))["files"]
        if not isinstance(files, dict) or not all(isinstance(v, dict) for v in files.values()):
            raise ValueError("'files' is not a map of records")
    except (ValueError, KeyError, TypeError, UnicodeDecodeError) as err:
        raise OutputError(f"{path}: not a tools' manifest ({err}); remove it if you made it") from err
    return files


def _write_manifest(directory, files):
    _replace_with(os.path.join(directory, DERIVED_MANIFEST),
                  (json.dumps({"files": files}, indent=1, sort_keys=True) + "\n").encode("utf-8"))


def _replace_with(path, data):
    """data into a new temporary file beside path (O_EXCL, O_NOFOLLOW), fsync, rename."""
    directory, name = os.path.split(path)
    for attempt in range(100):
        temp = os.path.join(directory or ".", f".armd-tmp-{os.getpid()}-{threading.get_ident()}-{attempt}-{name}")
        try:
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
            break
        except FileExistsError:
            continue
        except OSError as err:
            raise OutputError(f"{path}: cannot create a file beside it: {err.strerror}") from err
    else:
        raise OutputError(f"{path}: cannot create a temporary file beside it (100 names taken)")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.rename(temp, path)  # replaces a directory entry: never follows a link at path
    except OSError as err:
        try:
            os.unlink(temp)
        except OSError:
            pass
        raise OutputError(f"{path}: cannot write: {err.strerror}") from err


def check_target(path, tool):
    """Why path may not be written (OutputError), else None. path's directory must exist."""
    directory, name = os.path.split(os.path.abspath(path))
    if not name:
        raise OutputError(f"{path}: not a file name")
    if name in ARMD_OUTPUT_NAMES or name.startswith(ARMD_RESERVED_PREFIXES):
        raise OutputError(f"{path}: {name} is a name armd writes into a run directory; "
                          f"{tool} never writes it (choose another output)")
    try:
        dst = os.stat(directory)
    except OSError as err:
        raise OutputError(f"{directory}: cannot write into it: {err.strerror}") from err
    if not stat.S_ISDIR(dst.st_mode):
        raise OutputError(f"{directory}: not a directory")
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as err:
        raise OutputError(f"{path}: {err.strerror}") from err
    if stat.S_ISLNK(st.st_mode):
        raise OutputError(f"{path}: a symbolic link; {tool} does not follow it (remove it or choose another output)")
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{path}: exists and is not a regular file; {tool} writes only files it made")
    record = read_manifest(directory).get(name)
    if record is None:
        raise OutputError(f"{path}: exists and no armd tool wrote it (not in {os.path.join(directory, DERIVED_MANIFEST)}); "
                          f"{tool} does not overwrite it: remove it or choose another output")
    if not _unchanged(record, st):
        raise OutputError(f"{path}: changed since {record.get('tool', 'a tool')} wrote it (inode, size or time "
                          f"differ from {DERIVED_MANIFEST}); {tool} does not overwrite it")
    return None


def write_file(path, data, tool):
    """Writes data (str or bytes) to path by the output rule; records it in the manifest."""
    if isinstance(data, str):
        data = data.encode("utf-8")
    path = os.fspath(path)
    with _lock:
        check_target(path, tool)
        _replace_with(path, data)
        directory, name = os.path.split(os.path.abspath(path))
        files = read_manifest(directory)
        files[name] = {**_stamp(os.lstat(path)), "tool": tool}
        _write_manifest(directory, files)


def append_file(path, text, tool):
    """path's earlier text (if a tool wrote it) and text, written by write_file."""
    path = os.fspath(path)
    with _lock:
        check_target(path, tool)
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                old = f.read(MAX_MANIFEST_BYTES)
        except FileNotFoundError:
            old = ""
    write_file(path, old + text, tool)


class _Stream:
    """A new file (O_EXCL, O_NOFOLLOW), recorded in the manifest as growing when created (so
    that a tool killed while writing it, SIGKILL included, leaves a file the next run may
    replace) and as it is when closed."""

    def __init__(self, path, tool):
        self.path, self.tool = path, tool
        check_target(path, tool)
        forget(path)
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        except OSError as err:
            raise OutputError(f"{path}: cannot create: {err.strerror}") from err
        self.file = os.fdopen(fd, "w", encoding="utf-8")
        directory, name = os.path.split(os.path.abspath(path))
        with _lock:
            files = read_manifest(directory)
            files[name] = {**_stamp(os.fstat(fd)), "tool": tool, "growing": True}
            _write_manifest(directory, files)

    def __enter__(self):
        return self.file

    def __exit__(self, *exc):
        self.file.close()
        directory, name = os.path.split(os.path.abspath(self.path))
        with _lock:
            files = read_manifest(directory)
            files[name] = {**_stamp(os.lstat(self.path)), "tool": self.tool}
            _write_manifest(directory, files)
        return False


def create_stream(path, tool):
    """with create_stream(path, tool) as f: a file written as it goes (a subprocess's log),
    created by the output rule (an earlier one only if a tool wrote it) and recorded at close."""
    return _Stream(os.fspath(path), tool)


def owns_directory(path):
    """True if path is a real directory (not a link) holding a tool manifest."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISDIR(st.st_mode) and os.path.isfile(os.path.join(path, DERIVED_MANIFEST)) and \
        not os.path.islink(os.path.join(path, DERIVED_MANIFEST))


def check_directory(path, tool):
    """OutputError unless make_directory(path, tool) would create path or accept it; creates nothing."""
    path = os.fspath(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as err:
        raise OutputError(f"{path}: {err.strerror}") from err
    if stat.S_ISLNK(st.st_mode):
        raise OutputError(f"{path}: a symbolic link; {tool} does not follow it (give the directory itself)")
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{path}: exists and is not a directory")
    if not owns_directory(path):
        raise OutputError(f"{path}: an existing directory that {tool} did not create (no {DERIVED_MANIFEST}); "
                          f"{tool} does not write into it: give a new directory")
    read_manifest(path)  # refuses a manifest that is not ours


def make_directory(path, tool):
    """Creates path (its parents as needed) for tool, or accepts it if it already holds a tool
    manifest (a directory a tool made). Anything else at path is refused, naming it."""
    path = os.fspath(path)
    check_directory(path, tool)
    if os.path.isdir(path):
        return
    parent = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(parent, exist_ok=True)
        os.mkdir(path, 0o755)
    except FileExistsError as err:
        raise OutputError(f"{path}: appeared while {tool} was creating it; give a new directory") from err
    except OSError as err:
        raise OutputError(f"{path}: cannot create the directory: {err.strerror}") from err
    with _lock:
        _write_manifest(path, {})


def record_file(path, tool):
    """Records in the tool manifest a regular file the caller itself just created (O_EXCL),
    such as a lock file, as it is now."""
    path = os.fspath(path)
    directory, name = os.path.split(os.path.abspath(path))
    with _lock:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"{path}: not a regular file")
        files = read_manifest(directory)
        files[name] = {**_stamp(st), "tool": tool}
        _write_manifest(directory, files)


def forget(path):
    """Removes path if the manifest records it unchanged (a tool's own file); else leaves it."""
    path = os.fspath(path)
    directory, name = os.path.split(os.path.abspath(path))
    with _lock:
        files = read_manifest(directory)
        record = files.get(name)
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            return
        if record is None or not _unchanged(record, st) or not stat.S_ISREG(st.st_mode):
            return
        try:
            os.unlink(path)
        except OSError as err:
            if err.errno != errno.ENOENT:
                raise OutputError(f"{path}: cannot remove: {err.strerror}") from err
        del files[name]
        _write_manifest(directory, files)


def save_figure(fig, path, tool, **savefig_args):
    """A matplotlib figure as PNG to path by the output rule (write_file)."""
    import io
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", **savefig_args)
    write_file(path, buffer.getvalue(), tool)


# ---------------------------------------------------------------- armd's own files

ARMD_MANIFEST = ".armd-manifest"   # armd's record of what it wrote (src/runtime/log_dir.cpp)
MAX_ARMD_MANIFEST_BYTES = 1 << 20  # log_dir.cpp kMaxManifestBytes: larger is not armd's


def _armd_manifest_lines(dir_fd, path):
    """The lines of armd's manifest in the directory, if armd would trust it (a regular file
    with one link, at most 1 MiB: log_dir.cpp manifestDistrust); else OutputError."""
    where = os.path.join(path, ARMD_MANIFEST)
    try:
        fd = os.open(ARMD_MANIFEST, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK, dir_fd=dir_fd)
    except FileNotFoundError:
        raise OutputError(f"{where}: no such file: nothing there is known to be armd's") from None
    except OSError as err:
        raise OutputError(f"{where}: cannot open: {err.strerror}") from err
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1 or st.st_size > MAX_ARMD_MANIFEST_BYTES:
            raise OutputError(f"{where}: not armd's manifest (a regular file with one link, at most "
                              f"{MAX_ARMD_MANIFEST_BYTES} bytes): nothing there is known to be armd's")
        return f.read().decode("utf-8", errors="replace").splitlines()


def _armd_entry(line):
    """(growing, inode, size, mtime_ns, name) of a manifest line "g|f inode size mtime_ns name", or None."""
    parts = line.split(" ", 4)
    if len(parts) != 5 or parts[0] not in ("g", "f") or not all(p.isdigit() for p in parts[1:4]) or not parts[4]:
        return None
    return parts[0] == "g", int(parts[1]), int(parts[2]), int(parts[3]), parts[4]


def drop_armd_outputs(log_dir, names):
    """Removes each of names (plain file names) from armd's log directory log_dir when armd's
    manifest there records it as armd left it (armd --replace's rule, log_dir.cpp
    matchesManifest: same inode, and same size and time, or at least the size for a file
    still growing when armd ended), then rewrites the manifest without it. armd's own lock on
    the directory (flock) is held meanwhile, so no armd runs there. A file the manifest does
    not record, or that changed since, stays. Returns [(name, bytes)] removed; OutputError
    when the directory is in use or its manifest is not armd's."""
    try:
        dir_fd = os.open(log_dir, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    except OSError as err:
        raise OutputError(f"{log_dir}: cannot open the log directory: {err.strerror}") from err
    try:
        try:
            import fcntl
            fcntl.flock(dir_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(f"{log_dir}: an armd run is writing into it; nothing was removed") from None
        lines = _armd_manifest_lines(dir_fd, log_dir)
        removed, kept_lines = [], []
        for line in lines:
            entry = _armd_entry(line)
            if entry is None or entry[4] not in names:
                kept_lines.append(line)
                continue
            growing, inode, size, mtime_ns, name = entry
            try:
                st = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
            except FileNotFoundError:
                continue  # gone already: the line goes too
            same = stat.S_ISREG(st.st_mode) and st.st_ino == inode and (
                st.st_size >= size if growing else (st.st_size == size and st.st_mtime_ns == mtime_ns))
            if not same:
                kept_lines.append(line)  # not what armd left: never armd-sweep's to remove
                continue
            os.unlink(name, dir_fd=dir_fd)
            removed.append((name, st.st_size))
        if len(kept_lines) != len(lines):
            # The file first, then its line: a crash in between leaves a line without a
            # file, which --replace ignores (the other way round it would refuse the file).
            temp = f".armd-tmp-{os.getpid()}-{threading.get_ident()}-{ARMD_MANIFEST}"
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644, dir_fd=dir_fd)
            with os.fdopen(fd, "wb") as f:
                f.write(("\n".join(kept_lines) + "\n").encode("utf-8"))
                f.flush()
                os.fsync(f.fileno())
            os.rename(temp, ARMD_MANIFEST, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
            os.fsync(dir_fd)
        return removed
    except OSError as err:
        raise OutputError(f"{log_dir}: cannot remove armd's files: {err.strerror}") from err
    finally:
        os.close(dir_fd)  # releases the flock

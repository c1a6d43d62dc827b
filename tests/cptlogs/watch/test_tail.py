"""Following a file read-only: complete records only, restarts said and followed."""

import os
import stat

from cptlogs.watch.tail import TailedFile, TailedFolder

HEADER = b"%% LOGSTART 1767225600.0\n"


def _append(path, data):
    with open(path, "ab") as f:
        f.write(data)


def test_a_half_written_line_is_held_back_until_complete(tmp_path):
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    tail = TailedFile(log, copy)
    assert tail.poll().added == 0 and not copy.exists() and not tail.exists  # not there yet
    _append(log, HEADER + b"0.0 NAV_X pNav 1")
    polled = tail.poll()
    assert polled.read == len(HEADER) + 16 and polled.added == len(HEADER)
    assert copy.read_bytes() == HEADER
    _append(log, b"2.5\n0.1 NAV")
    tail.poll()
    assert copy.read_bytes() == HEADER + b"0.0 NAV_X pNav 12.5\n"
    tail.close()


def test_the_log_is_opened_read_only_and_left_as_it_is(tmp_path):
    log = tmp_path / "a.alog"
    log.write_bytes(HEADER + b"0.0 NAV_X pNav 1\n")
    log.chmod(stat.S_IRUSR | stat.S_IRGRP)  # a writer's file we may only read
    before = os.stat(log)
    tail = TailedFile(log, tmp_path / "copy" / "a.alog")
    assert tail.poll().added == len(log.read_bytes())
    flags = _open_flags(tail.fd)
    assert flags & os.O_ACCMODE == os.O_RDONLY
    after = os.stat(log)
    assert (after.st_mtime_ns, after.st_size, after.st_mode) == (
        before.st_mtime_ns, before.st_size, before.st_mode)
    tail.close()


def _open_flags(fd):
    import fcntl

    return fcntl.fcntl(fd, fcntl.F_GETFL)


def test_truncation_is_said_and_the_file_read_again(tmp_path):
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    log.write_bytes(HEADER + b"0.0 NAV_X pNav 1\n0.1 NAV_X pNav 2\n")
    tail = TailedFile(log, copy)
    tail.poll()
    with open(log, "r+b") as f:
        f.truncate(len(HEADER) + 17)
    polled = tail.poll()
    assert len(polled.restarts) == 1 and "truncated" in polled.restarts[0]
    assert str(log) in polled.restarts[0]
    assert copy.read_bytes() == HEADER + b"0.0 NAV_X pNav 1\n"


def test_replacement_by_a_new_file_is_said_and_followed(tmp_path):
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    log.write_bytes(HEADER + b"0.0 NAV_X pNav 1\n")
    tail = TailedFile(log, copy)
    tail.poll()
    new = tmp_path / "new.alog"
    new.write_bytes(HEADER + b"5.0 NAV_X pNav 9\n0.1 NAV_X pNav 2\n")
    os.replace(new, log)  # rotation: another inode under the name
    polled = tail.poll()
    assert polled.restarts == [f"{log}: replaced by a new file; reading it again from the start"]
    assert copy.read_bytes() == new_bytes(log)


def new_bytes(path):
    return path.read_bytes()


def test_a_rewrite_in_place_is_noticed_by_its_first_bytes(tmp_path):
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    log.write_bytes(HEADER + b"0.0 NAV_X pNav 1\n")
    tail = TailedFile(log, copy)
    tail.poll()
    with open(log, "r+b") as f:  # same inode, same length, other content
        f.write(HEADER.replace(b"1767225600", b"1767229999"))
    polled = tail.poll()
    assert "rewritten" in polled.restarts[0]
    assert copy.read_bytes() == log.read_bytes()


def test_a_text_file_cut_and_written_again_past_what_was_read_is_noticed(tmp_path):
    """Cut back between two polls and grown past the length read: the bytes before where
    reading stopped are no longer the ones read."""
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    lines = [b"%.1f NAV_X pNav %d\n" % (i / 10, i) for i in range(10)]
    log.write_bytes(HEADER + b"".join(lines))
    tail = TailedFile(log, copy)
    tail.poll()
    with open(log, "r+b") as f:  # past the first bytes kept
        f.truncate(len(HEADER) + sum(map(len, lines[:5])))
    _append(log, b"".join(line.replace(b"pNav", b"pNav2") for line in lines[5:]))
    polled = tail.poll()
    assert polled.restarts == [f"{log}: rewritten (the last bytes read changed); reading it "
                               "again from the start"]
    assert copy.read_bytes() == log.read_bytes()
    _append(log, b"0.3 NAV_X pNav 9\n")
    assert tail.poll().restarts == [] and copy.read_bytes() == log.read_bytes()


def test_a_removed_file_keeps_what_was_read(tmp_path):
    log, copy = tmp_path / "a.alog", tmp_path / "copy" / "a.alog"
    log.write_bytes(HEADER)
    tail = TailedFile(log, copy)
    tail.poll()
    log.unlink()
    assert tail.poll().restarts == [] and copy.read_bytes() == HEADER


def test_a_folder_follows_its_files_as_they_appear(tmp_path):
    folder, copy = tmp_path / "sci", tmp_path / "copy" / "sci"
    folder.mkdir()
    (folder / "nav.csv").write_bytes(b"time,x,y\n1.0,2.0,3")
    (folder / ".hidden").write_bytes(b"x\n")
    tail = TailedFolder(folder, copy)
    tail.poll()
    assert sorted(p.name for p in copy.iterdir()) == ["nav.csv"]
    assert (copy / "nav.csv").read_bytes() == b"time,x,y\n"
    (folder / "adcp.csv").write_bytes(b"time,east,north\n")
    _append(folder / "nav.csv", b".0\n")
    tail.poll()
    assert (copy / "adcp.csv").read_bytes() == b"time,east,north\n"
    assert (copy / "nav.csv").read_bytes() == b"time,x,y\n1.0,2.0,3.0\n"
    tail.close()

"""Limits on what is unpacked (issue 15): a 4.8 MB SSP archive wrote 4 GiB to the temporary
folder, with a 2 GiB member inside an FMU inside it. Each archive and each FMU is checked from
its headers (sizes, ratio, members, names, kinds, flags) and counted while it inflates; over a
limit is an ArchiveError naming the member and the limit, and nothing stays extracted."""
import zipfile
import zlib

import pytest

from crafted_zips import patch, write_zip
from orchestrator.safety import archive
from orchestrator.safety.archive import FMU_LIMITS, SSP_LIMITS, ArchiveError

MIB = 2 ** 20


def _refused(path, limits, *words, extract_to=None):
    with pytest.raises(ArchiveError) as error:
        if extract_to is None:
            archive.check(path, limits)
        else:
            archive.extract(path, extract_to, limits)
    message = str(error.value)
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    assert len(message) < 400, message
    return message


def test_our_fmus_are_within_the_fmu_limits():
    """The limits admit what we build (the Structure, with the compiled kernels it carries:
    84 members and 5.2 MB, 112 and 10.7 MB when its build compiled them; ratio ≤ 28 : 1),
    20 times over."""
    from orchestrator.run.fmus import build_fmus

    for path in build_fmus("fmus/dist").values():
        members = archive.check(path, FMU_LIMITS)
        assert len(members) < FMU_LIMITS.members / 100, "far inside the member cap"
        assert sum(m.file_size for m in members) < FMU_LIMITS.total_bytes / 20


def test_a_member_larger_than_its_limit_is_refused_from_its_header(tmp_path):
    """The header says 2 GiB (the size of the member that filled /tmp): refused before a
    byte is inflated."""
    path = write_zip(tmp_path / "big.fmu", {"modelDescription.xml": b"<x/>", "blob": b"x" * 100})
    patch(path, "blob", usize=2 * 1024 * MIB - 1, csize=100 * MIB)
    _refused(path, FMU_LIMITS, "member 'blob'", "2,147,483,647 bytes uncompressed",
             f"{FMU_LIMITS.member_bytes:,}")


def test_members_beyond_the_total_are_refused_from_their_headers(tmp_path):
    path = write_zip(tmp_path / "total.ssp", {f"m{k}": b"y" * 100 for k in range(3)})
    for k in range(3):
        patch(path, f"m{k}", usize=200 * MIB, csize=100 * MIB)    # 600 MiB, 2 : 1 each
    _refused(path, SSP_LIMITS, "member 'm2'", f"{SSP_LIMITS.total_bytes:,} bytes")


def test_a_highly_compressed_member_is_refused(tmp_path):
    """2 MiB of zeros deflate 500 : 1: a bomb's shape, refused above 100 : 1."""
    path = write_zip(tmp_path / "bomb.ssp", {"zeros": bytes(2 * MIB)})
    _refused(path, SSP_LIMITS, "member 'zeros'", "compressed", "100 : 1")


def test_small_members_may_compress_well(tmp_path):
    """Below 1 MiB a ratio cannot bomb anything: a 500 kB XML of one repeated line passes."""
    path = write_zip(tmp_path / "xml.ssp", {"a.xml": b"<v/>" * 125_000})
    assert archive.check(path, SSP_LIMITS)[0].file_size == 500_000


def test_too_many_members_are_refused_from_the_end_record(tmp_path, monkeypatch):
    """The count comes from the end-of-central-directory record, before zipfile reads the
    central directory (a million entries would take ~500 MB of ZipInfo objects)."""
    path = write_zip(tmp_path / "many.ssp", {f"f{k}": b"" for k in range(SSP_LIMITS.members + 1)})

    def never(self):
        raise AssertionError("the central directory was parsed")

    monkeypatch.setattr(zipfile.ZipFile, "_RealGetContents", never)
    _refused(path, SSP_LIMITS, "1,001 members", "1,000")


def test_a_header_that_lies_about_the_size_cannot_get_past(tmp_path):
    """A member that says 10 bytes and inflates to 2 MiB: no more than 10 bytes are written
    and the member is refused as corrupt (its CRC is of the 2 MiB)."""
    path = write_zip(tmp_path / "lie.ssp", {"lie": b"z" * (2 * MIB)})
    patch(path, "lie", usize=10)
    out = tmp_path / "out"
    out.mkdir()
    _refused(path, SSP_LIMITS, "member 'lie'", "corrupt", extract_to=out)
    assert (out / "lie").stat().st_size <= 10


def test_a_header_that_claims_more_than_the_data_holds_is_refused(tmp_path):
    path = write_zip(tmp_path / "short.ssp", {"short": b"q" * 1000})
    patch(path, "short", usize=5000)
    out = tmp_path / "out"
    out.mkdir()
    _refused(path, SSP_LIMITS, "member 'short'", "corrupt", extract_to=out)


def test_a_bad_crc_is_refused(tmp_path):
    path = write_zip(tmp_path / "crc.ssp", {"data": b"0123456789" * 100}, zipfile.ZIP_STORED)
    patch(path, "data", crc=zlib.crc32(b"something else"))
    out = tmp_path / "out"
    out.mkdir()
    _refused(path, SSP_LIMITS, "member 'data'", "corrupt", "CRC", extract_to=out)


@pytest.mark.parametrize("fields, words", [
    ({"flags": 0x1}, ("is encrypted",)),
    ({"method": 99}, ("compression method 99",)),          # AES, as WinZip writes it
    ({"attr": (0o120777 << 16)}, ("is a symlink",)),
    ({"attr": (0o020666 << 16)}, ("not a regular file",)),  # a character device
])
def test_a_member_of_a_refused_kind_or_flag_is_refused(tmp_path, fields, words):
    path = write_zip(tmp_path / "kind.ssp", {"member": b"data"})
    patch(path, "member", **fields)
    _refused(path, SSP_LIMITS, "member 'member'", *words, "refused")


@pytest.mark.filterwarnings("ignore:Duplicate name")
@pytest.mark.parametrize("names, words", [
    (["resources/a.fmu", "resources/a.fmu/evil.txt"],
     ("'resources/a.fmu/evil.txt'", "under the file member 'resources/a.fmu'")),
    (["resources/" + "a" * 300], ("(310 characters)", "longer than 255 bytes")),
    (["x/" * 600 + "y"], ("(1201 characters)", "longer than 1024 characters")),
    (["twice", "twice"], ("'twice' appears twice",)),
    (["C:/Windows/evil"], ("absolute path",)),
    (["a/../../evil"], ("zip slip",)),
])
def test_a_member_name_that_cannot_be_extracted_safely_is_refused(tmp_path, names, words):
    path = tmp_path / "names.ssp"
    with zipfile.ZipFile(path, "w") as zf:
        for name in names:
            zf.writestr(name, b"data")
    _refused(path, SSP_LIMITS, *words)


def test_a_file_that_is_not_a_zip_is_refused(tmp_path):
    (tmp_path / "text.fmu").write_text("not a zip")
    _refused(tmp_path / "text.fmu", FMU_LIMITS, "not a readable FMU (zip)")


def test_an_fmu_without_a_model_description_is_refused(tmp_path):
    path = write_zip(tmp_path / "empty.fmu", {"readme.txt": b"hello"})
    with pytest.raises(ArchiveError, match="no modelDescription.xml"):
        archive.check_fmu(path)


def test_extraction_writes_only_new_files_inside_the_folder(tmp_path):
    """A member is written with O_EXCL | O_NOFOLLOW: never through a link that is already
    there."""
    path = write_zip(tmp_path / "ok.ssp", {"dir/a.txt": b"a", "b.txt": b"b"})
    out = tmp_path / "out"
    out.mkdir()
    (out / "b.txt").symlink_to(tmp_path / "victim.txt")
    _refused(path, SSP_LIMITS, "member 'b.txt'", "cannot be written", extract_to=out)
    assert not (tmp_path / "victim.txt").exists()

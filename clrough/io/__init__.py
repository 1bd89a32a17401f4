"""Files clrough writes and reads: atomic writes (:mod:`.atomic`), folders written whole and
proven clrough's (:mod:`.folder`), one writer per output (:mod:`.lock`), and reads that never
hang or trust a header (:mod:`.read`)."""

from .atomic import (
    WriteError,
    check_output_file,
    check_output_path,
    json_bytes,
    save_json,
    size_text,
    write_bytes,
)
from .folder import (
    MANIFEST,
    MANIFEST_FORMAT,
    MANIFEST_SCHEMA,
    STORE_MARKER,
    add_to_folder,
    check_apart,
    check_outside_outputs,
    check_replaceable,
    manifest_files,
    new_folder,
    owned_files,
    verify_folder,
    write_folder,
)
from .lock import output_lock
from .read import UnsafeFile, load_npy, open_regular, read_json, read_npy, read_npz, read_regular

__all__ = [
    "MANIFEST",
    "MANIFEST_FORMAT",
    "MANIFEST_SCHEMA",
    "STORE_MARKER",
    "UnsafeFile",
    "WriteError",
    "add_to_folder",
    "check_apart",
    "check_output_file",
    "check_output_path",
    "check_outside_outputs",
    "check_replaceable",
    "json_bytes",
    "load_npy",
    "manifest_files",
    "new_folder",
    "open_regular",
    "output_lock",
    "owned_files",
    "read_json",
    "read_npy",
    "read_npz",
    "read_regular",
    "save_json",
    "size_text",
    "verify_folder",
    "write_bytes",
    "write_folder",
]

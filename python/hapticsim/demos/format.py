"""The demonstration file format, as one module: the byte codec (:mod:`hapticsim.demos.codec`) and the
dataset API over it (:mod:`hapticsim.demos.dataset`). Kept so that ``hapticsim.demos.format`` imports
keep working; new code imports from the module that holds what it uses."""

from hapticsim.demos.codec import (
    ALIGN,
    ARRAY_SCHEMA,
    DIGEST_BYTES,
    ENV_CONFIG_KEYS,
    FORMAT_NAME,
    FORMAT_VERSION,
    MAGIC,
    MAX_ARRAYS,
    MAX_FILE_BYTES,
    MAX_HEADER_BYTES,
    MAX_JSON_DEPTH,
    MAX_NAME_CHARS,
    MAX_NDIM,
    OPTIONAL_ARRAY_SCHEMA,
    PARTIAL_SUFFIX,
    REQUIRED_META,
    STORABLE_DTYPES,
    SUFFIX,
    VISUAL_RAYS,
    DemoFormatError,
    decode_demonstration,
    encode_demonstration,
    env_config_of,
    printable,
    read_file,
    write_demonstration,
)
from hapticsim.demos.dataset import (
    DISTANCE_LAYOUTS,
    LAYOUT_FIELDS,
    OBS_DIMS,
    OPERATOR_STYLE_KEYS,
    Demonstration,
    load_directory,
    load_pairs,
    read_demonstration,
)

__all__ = ["ALIGN", "ARRAY_SCHEMA", "DIGEST_BYTES", "DISTANCE_LAYOUTS", "ENV_CONFIG_KEYS", "FORMAT_NAME",
           "FORMAT_VERSION", "LAYOUT_FIELDS", "MAGIC", "MAX_ARRAYS", "MAX_FILE_BYTES", "MAX_HEADER_BYTES",
           "MAX_JSON_DEPTH", "MAX_NAME_CHARS", "MAX_NDIM", "OBS_DIMS", "OPERATOR_STYLE_KEYS",
           "OPTIONAL_ARRAY_SCHEMA", "PARTIAL_SUFFIX", "REQUIRED_META", "STORABLE_DTYPES", "SUFFIX", "VISUAL_RAYS",
           "DemoFormatError", "Demonstration", "decode_demonstration", "encode_demonstration", "env_config_of",
           "load_directory", "load_pairs", "printable", "read_demonstration", "read_file", "write_demonstration"]

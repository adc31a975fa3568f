"""BakeOptions: every option of a bake, as one frozen value shared by the command line
(cli/cmd_bake.py builds one), the API (`envbake.bake(IN, OUT, size=128)` makes one from its
keywords), `bake` and its engine targets (pipeline/baking.py read it), the manifest (which
records it under "options") and `check` (which reads it back from a bake's manifest).

The field names are the API's keywords; the CLI's options are the same names with dashes
(`irradiance_size` is `--irradiance-size`), except `strength` (`--window-strength`), `lut_format` and `ltc_format`
(`--lut-pixel-format`, `--ltc-pixel-format`): option_name says.
"""
import dataclasses
import warnings
from dataclasses import dataclass
from typing import Optional, Tuple

from ..config import IRRADIANCE_SIZE, LUT_SIZE, SH_BANDS, SPECULAR_SIZE
from ..errors import UsageError

def option_name(field):
    """The `envbake bake` option of a BakeOptions field."""
    return {"lut_format": "--lut-pixel-format", "strength": "--window-strength",
            "ltc_format": "--ltc-pixel-format"}.get(field, "--" + field.replace("_", "-"))


# the API's old keyword names, still taken (with a DeprecationWarning, never printed by envbake)
RENAMED = {"format": "container", "cube_format": "pixel_format"}


@dataclass(frozen=True)
class BakeOptions:
    """Every option of a bake, frozen. BakeOptions(size=128, container="ktx2"); .of(options,
    **keywords) replaces fields by name; .record() is what manifest.json holds under
    "options" and .from_record() reads it back; .command_line() is the `envbake bake` options
    that make the same bake; .environment() the keywords of load_environment."""
    # files
    container: str = "dds"                  # dds, ktx2 or exr
    pixel_format: Optional[str] = None      # of the cube maps; None: rgba16f, or the target's own
    bc6h_quality: str = "basic"
    dds_header: str = "dx10"
    supercompress: Optional[str] = None     # "zstd": KTX2 levels
    # specular
    size: int = SPECULAR_SIZE
    levels: Optional[int] = None            # None: down to an 8 x 8 face
    samples: Optional[int] = None
    source_size: Optional[int] = None
    clamp: Optional[float] = None
    lobe: str = "ggx"
    phong_exponents: Optional[Tuple[float, ...]] = None
    method: str = "accurate"                # or "fast": the runtime probe filter's taps
    # diffuse
    irradiance_size: int = IRRADIANCE_SIZE
    irradiance_method: str = "sh"
    bands: int = SH_BANDS
    window: str = "auto"
    strength: Optional[float] = None
    # LUT and tables
    lut_size: int = LUT_SIZE
    lut_samples: Optional[int] = None
    lut_format: str = "rg16f"
    multiscatter: bool = False
    cloth: bool = False
    ltc: bool = False
    ltc_size: int = 64
    ltc_format: str = "rgba32f"
    multitap: Optional[int] = None
    # engine targets
    target: Optional[str] = None
    into: Optional[str] = None              # --target gltf: the model to light
    gltf_convention: Optional[str] = None
    # how the environment is read: the frame and colour
    sanitize: bool = False
    input_space: Optional[str] = None
    input_transfer: Optional[str] = None
    output_space: Optional[str] = None
    rotate: float = 0.0
    up: str = "y"
    mirror: Optional[str] = None

    def __post_init__(self):
        if self.phong_exponents is not None and not isinstance(self.phong_exponents, tuple):
            object.__setattr__(self, "phong_exponents", tuple(self.phong_exponents))
        if self.multitap is not None:
            object.__setattr__(self, "multitap", int(self.multitap))

    @classmethod
    def of(cls, options=None, **keywords):
        """`options` (a BakeOptions, or None for the defaults) with `keywords` replaced; an
        unknown keyword is a UsageError naming it."""
        for old, new in RENAMED.items():
            if old in keywords:
                warnings.warn(f"bake({old}=...) is now bake({new}=...)", DeprecationWarning,
                              stacklevel=3)
                value = keywords.pop(old)
                if keywords.get(new, value) != value:
                    raise UsageError(f"bake: {old}={value!r} and {new}={keywords[new]!r} disagree")
                keywords[new] = value
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(keywords) - names)
        if unknown:
            raise UsageError(f"bake: no option {', '.join(unknown)}; the options are "
                             f"{', '.join(sorted(names))}")
        base = options if options is not None else cls()
        return dataclasses.replace(base, **keywords) if keywords else base

    def environment(self):
        """The keywords of load_environment these options give."""
        return dict(sanitize=self.sanitize, input_space=self.input_space,
                    working_space=self.output_space, rotate=self.rotate, up=self.up,
                    mirror=self.mirror, input_transfer=self.input_transfer)

    def record(self):
        """The manifest's "options": every field, JSON-ready."""
        out = dataclasses.asdict(self)
        if out["phong_exponents"] is not None:
            out["phong_exponents"] = list(out["phong_exponents"])
        return out

    @classmethod
    def from_record(cls, record):
        """The options a manifest's "options" record holds (unknown keys, from a newer envbake,
        are left out)."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in record.items() if k in names})

    def changed(self):
        """{name: value} of the options that differ from the defaults."""
        default = BakeOptions()
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) != getattr(default, f.name)}

    def command_line(self):
        """The `envbake bake` options that make these (the inputs and -o left out)."""
        words = []
        for name, value in self.changed().items():
            option = option_name(name)
            if value is True:
                words.append(option)
            elif name == "phong_exponents":
                words += [option, ",".join(f"{v:g}" for v in value)]
            else:
                words += [option, f"{value:g}" if isinstance(value, float) else str(value)]
        return words

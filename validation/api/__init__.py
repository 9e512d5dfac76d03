"""The Python API: the names a researcher needs, each a call into the rooms below. ``import mrptmd`` exports them
(its ``__all__`` is their one list); the redundant aliases mark each import here as a re-export. Results are typed,
turn into pandas frames (``to_frame``) and draw themselves (``plot``)."""

from mrptmd.validation.api.building import Building as Building
from mrptmd.validation.api.calibration import CalibrationSpec as CalibrationSpec
from mrptmd.validation.api.calibration import calibrate as calibrate
from mrptmd.validation.api.device import FIGURE_5_CURRENTS_A as FIGURE_5_CURRENTS_A
from mrptmd.validation.api.device import RIG_AMPLITUDE_MM as RIG_AMPLITUDE_MM
from mrptmd.validation.api.device import Device as Device
from mrptmd.validation.api.export import CExport as CExport
from mrptmd.validation.api.export import export_c as export_c
from mrptmd.validation.api.identify import IdentifyResult as IdentifyResult
from mrptmd.validation.api.identify import identify as identify
from mrptmd.validation.api.results import DesignResult as DesignResult
from mrptmd.validation.api.results import FrequencyResponse as FrequencyResponse
from mrptmd.validation.api.results import PosteriorResult as PosteriorResult
from mrptmd.validation.api.results import ResonanceMap as ResonanceMap
from mrptmd.validation.api.results import SeismicResult as SeismicResult
from mrptmd.validation.api.runs import design as design
from mrptmd.validation.api.seismic import MODES as MODES
from mrptmd.validation.api.seismic import record as record
from mrptmd.validation.api.seismic import record_from_array as record_from_array
from mrptmd.validation.api.seismic import seismic as seismic
from mrptmd.validation.api.seismic import synthetic_record as synthetic_record
from mrptmd.validation.building.controllers import LAWS as LAWS
from mrptmd.validation.building.records import RECORDS as RECORDS
from mrptmd.validation.building.records import Record as Record
from mrptmd.validation.building.synthetic_motions import SITES as SITES
from mrptmd.validation.building.synthetic_motions import Site as Site
from mrptmd.validation.device.forms import FORMS as FORMS
from mrptmd.validation.device.forms import DeviceForm as DeviceForm

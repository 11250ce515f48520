"""XML parsed safely, for every loader that reads XML (SVG drawings, OSM XML).

``defusedxml`` refuses DTDs, entity declarations and external references, the ways an XML file
can make a parser fetch, expand or read what the file does not contain; each refusal and each
syntax error becomes one :class:`FloorPlanError` line naming the file.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import defusedxml
import defusedxml.ElementTree as DET

from ..errors import FloorPlanError

_REFUSALS = {
    defusedxml.DTDForbidden: "a DOCTYPE (DTD) is not allowed in a floor plan; delete the "
                             "<!DOCTYPE ...> declaration",
    defusedxml.EntitiesForbidden: "entity declarations are not allowed",
    defusedxml.ExternalReferenceForbidden: "external references are not allowed",
}


def parse_safe_xml(data: bytes, source: str | None, what: str = "SVG/XML") -> ET.Element:
    """The root of an XML document parsed by ``defusedxml`` (no DTD, entities or external
    references); any refusal or syntax error is a FloorPlanError naming ``source``."""
    try:
        return DET.fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except defusedxml.DefusedXmlException as exc:
        why = next((text for kind, text in _REFUSALS.items() if isinstance(exc, kind)),
                   type(exc).__name__)
        raise FloorPlanError(f"refused unsafe {what}: {why}", source) from None
    except ET.ParseError as exc:
        raise FloorPlanError(f"not well-formed XML: {exc}", source) from None
    except (LookupError, UnicodeError) as exc:  # the XML declaration names a bad encoding
        raise FloorPlanError(f"cannot decode the XML: {exc}", source) from None

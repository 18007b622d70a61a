<?xml version="1.0" encoding="UTF-8"?>
<!-- File produced by: bsdf2ttree -t3 -g 3 -e 'lamb(ix,iy,iz,ox,oy,oz)=0.2/PI;' lamb -->
<WindowElement xmlns="http://windows.lbl.gov" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:schemaLocation="http://windows.lbl.gov/BSDF-v1.4.xsd">
<WindowElementType>System</WindowElementType>
<FileType>BSDF</FileType>
<Optical>
<Layer>
	<Material>
		<Name>Name</Name>
		<Manufacturer>Manufacturer</Manufacturer>
		<DeviceType>Other</DeviceType>
	</Material>
	<Geometry></Geometry>
	<DataDefinition>
		<IncidentDataStructure>TensorTree3</IncidentDataStructure>
	</DataDefinition>
	<WavelengthData>
		<LayerNumber>System</LayerNumber>
		<Wavelength unit="Integral">Visible</Wavelength>
		<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>
		<DetectorSpectrum>ASTM E308 1931 Y.dsp</DetectorSpectrum>
		<WavelengthDataBlock>
			<WavelengthDataDirection>Reflection Back</WavelengthDataDirection>
			<AngleBasis>LBNL/Shirley-Chiu</AngleBasis>
			<ScatteringDataType>BTDF</ScatteringDataType>
			<ScatteringData>
{
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
}
			</ScatteringData>
		</WavelengthDataBlock>
	</WavelengthData>
	<WavelengthData>
		<LayerNumber>System</LayerNumber>
		<Wavelength unit="Integral">Visible</Wavelength>
		<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>
		<DetectorSpectrum>ASTM E308 1931 Y.dsp</DetectorSpectrum>
		<WavelengthDataBlock>
			<WavelengthDataDirection>Transmission Back</WavelengthDataDirection>
			<AngleBasis>LBNL/Shirley-Chiu</AngleBasis>
			<ScatteringDataType>BTDF</ScatteringDataType>
			<ScatteringData>
{
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
    { 6.366199e-02 }
    { 0.000000e+00 }
}
			</ScatteringData>
		</WavelengthDataBlock>
	</WavelengthData>
</Layer>
</Optical>
</WindowElement>

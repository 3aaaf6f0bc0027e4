<lensdatabase version="1">
    <!-- Excerpts of lensfun's database (Debian's liblensfun-data-v1 0.3.3: slr-nikon.xml,
         slr-canon.xml, slr-samyang.xml, mil-olympus.xml), shortened to their geometry.
         lensfun's data is licensed CC-BY-SA 3.0 (see README.md in this folder). -->
    <mount>
        <name>Nikon F AF</name>
        <compat>Nikon F</compat>
        <compat>Nikon F AI</compat>
        <compat>Nikon F AI-S</compat>
    </mount>
    <camera>
        <maker>Nikon Corporation</maker>
        <maker lang="en">Nikon</maker>
        <model>Nikon D7100</model>
        <model lang="en">D7100</model>
        <mount>Nikon F AF</mount>
        <cropfactor>1.534</cropfactor>
    </camera>
    <camera>
        <maker>Canon</maker>
        <model>Canon EOS 5D Mark III</model>
        <model lang="en">EOS 5D Mark III</model>
        <mount>Canon EF</mount>
        <cropfactor>1</cropfactor>
    </camera>
    <camera>
        <maker>Olympus Imaging Corp.</maker>
        <maker lang="en">Olympus</maker>
        <model>E-M5</model>
        <mount>Micro 4/3 System</mount>
        <cropfactor>2</cropfactor>
    </camera>
    <lens>
        <maker>Samyang</maker>
        <model>Samyang 8mm f/3.5 Fish-Eye CS</model>
        <model lang="de">Samyang 8mm f/3.5 Fischauge CS</model>
        <mount>Canon EF</mount>
        <mount>Nikon F AI</mount>
        <mount>Micro 4/3 System</mount>
        <type>stereographic</type>
        <cropfactor>1.534</cropfactor>
        <calibration>
            <distortion model="ptlens" focal="8" a="0.04098" b="-0.15413" c="0.11977"/>
        </calibration>
    </lens>
    <lens>
        <maker>Canon</maker>
        <model>Canon EF 8-15mm f/4L Fisheye USM</model>
        <model lang="de">Canon EF 8-15mm f/4L Fischauge USM</model>
        <mount>Canon EF</mount>
        <type>equisolid</type>
        <cropfactor>1</cropfactor>
        <calibration>
            <distortion model="ptlens" focal="8" a="0.3872" b="-0.71595" c="0.4026"/>
            <distortion model="ptlens" focal="10" a="-0.0544" b="0.1525" c="-0.13653"/>
            <distortion model="ptlens" focal="12" a="-0.03221" b="0.11073" c="-0.11648"/>
            <distortion model="ptlens" focal="14" a="-0.00184" b="0.02215" c="-0.03559"/>
            <distortion model="ptlens" focal="15" a="-0.03003" b="0.11503" c="-0.13108"/>
        </calibration>
    </lens>
    <lens>
        <maker>Nikon</maker>
        <model>Nikon AF DX Fisheye-Nikkor 10.5mm f/2.8G ED</model>
        <model lang="en">Nikkor AF 10.5mm f/2.8G DX ED Fisheye</model>
        <mount>Nikon F AF</mount>
        <type>equisolid</type>
        <cropfactor>1.523</cropfactor>
        <calibration>
            <distortion model="ptlens" focal="10.5" a="0.03347" b="-0.0964" c="0.08113"/>
            <real-focal-length focal="10.5" real-focal="10.31"/>
        </calibration>
    </lens>
    <lens>
        <maker>Olympus</maker>
        <model>Olympus M.Zuiko Digital ED 8mm f/1.8 Fisheye Pro</model>
        <mount>Micro 4/3 System</mount>
        <type>equisolid</type>
        <cropfactor>2</cropfactor>
        <aspect-ratio>4:3</aspect-ratio>
        <calibration>
            <distortion model="poly3" focal="8" k1="-0.00531"/>
        </calibration>
    </lens>
</lensdatabase>

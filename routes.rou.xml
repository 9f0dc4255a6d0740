<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 02:05:49.885486 by Eclipse SUMO randomTrips.py v1.28.0
<configuration>
    <net-file value="/tmp/pytest-of-root/pytest-111/town0/town.net.xml"/>
    <output-trip-file value="/tmp/pytest-of-root/pytest-111/town0/ped.rou.xml"/>
    <persons value="True"/>
    <prefix value="ped"/>
    <seed value="43"/>
    <min-distance value="300.0"/>
    <end value="9.9"/>
    <period value="0.2"/>
</configuration>
-->

<!-- generated on 2026-12-14T02:05:49.872658+00:00 by Eclipse SUMO duarouter 1.28.0
<duarouterConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/duarouterConfiguration.xsd">

    <input>
        <net-file value="/tmp/pytest-of-root/pytest-111/town0/town.net.xml"/>
        <route-files value="/tmp/pytest-of-root/pytest-111/town0/ped.rou.xml"/>
    </input>

    <output>
        <output-file value="routes.rou.xml"/>
        <alternatives-output value="NUL"/>
    </output>

    <report>
        <no-warnings value="true"/>
        <ignore-errors value="true"/>
        <no-step-log value="true"/>
    </report>

</duarouterConfiguration>
-->

<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <person id="ped0" depart="0.00">
        <walk edges="A0left0 B0A0 C0B0 D0C0 D0D1 D1right1"/>
    </person>
    <person id="ped1" depart="0.20">
        <walk edges="B3B2 B2B1 B1B0 A0B0 left0A0"/>
    </person>
    <person id="ped2" depart="0.40">
        <walk edges="C0D0 C0C1 C1C2 C2C3 C3B3 B3A3 A3left3"/>
    </person>
    <person id="ped3" depart="0.60">
        <walk edges="B3C3 B2B3 B2B1 A1B1 A1A0 A0left0"/>
    </person>
    <person id="ped4" depart="0.80">
        <walk edges="A1A0 A2A1 A2A3 A3B3 C3B3 D3C3 right3D3"/>
    </person>
    <person id="ped5" depart="1.00">
        <walk edges="D1D2 D1C1 C1B1 B1A1 A1left1"/>
    </person>
    <person id="ped6" depart="1.20">
        <walk edges="D0D1 D1D2 D2D3 D3right3"/>
    </person>
    <person id="ped7" depart="1.40">
        <walk edges="A3B3 B3C3 C3D3 D2D3 D1D2 D0D1 bottom3D0"/>
    </person>
    <person id="ped8" depart="1.60">
        <walk edges="D3right3 D2D3 D2D1 C1D1 B1C1 A1B1 A1A0"/>
    </person>
    <person id="ped9" depart="1.80">
        <walk edges="A3left3 B3A3 B2B3 C2B2 C1C2 C0C1 D0C0"/>
    </person>
    <person id="ped10" depart="2.00">
        <walk edges="D3right3 C3D3 B3C3 A3B3 top0A3"/>
    </person>
    <person id="ped11" depart="2.20">
        <walk edges="D2D1 C1D1 B1C1 A1B1 A1A0 A0left0"/>
    </person>
    <person id="ped12" depart="2.40">
        <walk edges="top1B3 C3B3 C2C3 C1C2 C0C1 D0C0"/>
    </person>
    <person id="ped13" depart="2.60">
        <walk edges="A1B1 B1C1 C1D1 D1D0"/>
    </person>
    <person id="ped14" depart="2.80">
        <walk edges="A3A2 A1A2 A0A1 bottom0A0"/>
    </person>
    <person id="ped15" depart="3.00">
        <walk edges="A0A1 B0A0 C0B0 D0C0 right0D0"/>
    </person>
    <person id="ped16" depart="3.20">
        <walk edges="right0D0 D0C0 C0C1 B1C1 B1A1 A2A1 left2A2"/>
    </person>
    <person id="ped17" depart="3.40">
        <walk edges="left0A0 A1A0 A1A2 B2A2 B2B3 B3C3"/>
    </person>
    <person id="ped18" depart="3.60">
        <walk edges="D2C2 B2C2 A2B2 A2A1 A1left1"/>
    </person>
    <person id="ped19" depart="3.80">
        <walk edges="B0A0 B1B0 B1B2 C2B2 D2C2 right2D2"/>
    </person>
    <person id="ped20" depart="4.00">
        <walk edges="C3D3 D2D3 D1D2 D0D1 right0D0"/>
    </person>
    <person id="ped21" depart="4.20">
        <walk edges="top1B3 C3B3 C2C3 C1C2 C1D1 D1D0"/>
    </person>
    <person id="ped22" depart="4.40">
        <walk edges="top0A3 B3A3 B2B3 B1B2 B0B1"/>
    </person>
    <person id="ped23" depart="4.60">
        <walk edges="A3top0 B3A3 B2B3 B1B2 B0B1"/>
    </person>
    <person id="ped24" depart="4.80">
        <walk edges="left0A0 A1A0 A2A1 A3A2 top0A3"/>
    </person>
    <person id="ped25" depart="5.00">
        <walk edges="A2B2 C2B2 D2C2 D3D2"/>
    </person>
    <person id="ped26" depart="5.20">
        <walk edges="A3A2 A1A2 A0A1"/>
    </person>
    <person id="ped27" depart="5.40">
        <walk edges="D1right1 D1C1 C1B1 B1B2 B2A2 A2A3"/>
    </person>
    <person id="ped28" depart="5.60">
        <walk edges="A3top0 A2A3 A1A2 A0A1 A0left0"/>
    </person>
    <person id="ped29" depart="5.80">
        <walk edges="A1A2 B2A2 C2B2 D2C2"/>
    </person>
    <person id="ped30" depart="6.00">
        <walk edges="right0D0 D0D1 D1D2 D2D3 D3C3"/>
    </person>
    <person id="ped31" depart="6.20">
        <walk edges="B0B1 B1B2 C2B2 D2C2 right2D2"/>
    </person>
    <person id="ped32" depart="6.40">
        <walk edges="D0C0 B0C0 A0B0"/>
    </person>
    <person id="ped33" depart="6.60">
        <walk edges="left3A3 A3A2 A2A1 B1A1 B0B1 B0C0"/>
    </person>
    <person id="ped34" depart="6.80">
        <walk edges="top2C3 C2C3 C1C2 C0C1 D0C0"/>
    </person>
    <person id="ped35" depart="7.00">
        <walk edges="bottom0A0 A0A1 A1A2 A2A3 B3A3"/>
    </person>
    <person id="ped36" depart="7.20">
        <walk edges="B0bottom1 B1B0 B2B1 B3B2 C3B3 C3top2"/>
    </person>
    <person id="ped37" depart="7.40">
        <walk edges="D3top3 D2D3 C2D2 C1C2 B1C1 B0B1"/>
    </person>
    <person id="ped38" depart="7.60">
        <walk edges="A3left3 B3A3 C3B3 D3C3 right3D3"/>
    </person>
    <person id="ped39" depart="7.80">
        <walk edges="left2A2 A1A2 B1A1 C1B1 D1C1 D0D1 bottom3D0"/>
    </person>
    <person id="ped40" depart="8.00">
        <walk edges="A3A2 B2A2 C2B2 D2C2 D1D2 D1right1"/>
    </person>
    <person id="ped41" depart="8.20">
        <walk edges="A2A1 A2B2 B2C2 C2D2 D1D2"/>
    </person>
    <person id="ped42" depart="8.40">
        <walk edges="C1C2 C3C2 C3B3 B3A3 top0A3"/>
    </person>
    <person id="ped43" depart="8.60">
        <walk edges="left3A3 A2A3 B2A2 C2B2 C1C2 C0C1 bottom2C0"/>
    </person>
    <person id="ped44" depart="8.80">
        <walk edges="A3left3 B3A3 B2B3 C2B2 C1C2 C0C1 C0D0 D0bottom3"/>
    </person>
    <person id="ped45" depart="9.00">
        <walk edges="D0bottom3 D0C0 C0B0 B1B0 A1B1"/>
    </person>
    <person id="ped46" depart="9.20">
        <walk edges="left3A3 A2A3 B2A2 C2B2 D2C2 right2D2"/>
    </person>
    <person id="ped47" depart="9.40">
        <walk edges="D3D2 D2D1 C1D1 B1C1 A1B1 A1A0 A0left0"/>
    </person>
    <person id="ped48" depart="9.60">
        <walk edges="D1D0 C0D0 B0C0 A0B0 bottom0A0"/>
    </person>
    <person id="ped49" depart="9.80">
        <walk edges="D3top3 D2D3 D1D2 D0D1 D0bottom3"/>
    </person>
</routes>

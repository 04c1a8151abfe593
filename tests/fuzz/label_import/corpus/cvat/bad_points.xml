<?xml version="1.0" encoding="utf-8"?>
<annotations>
    <version>1.1</version>
    <meta>
        <task>
            <name>r.dogrec</name>
            <size>2</size>
            <mode>annotation</mode>
            <overlap>0</overlap>
            <labels>
                <label>
                    <name>dynamic</name>
                    <type>polygon</type>
                    <attributes>
                        <attribute>
                            <name>heading_deg</name>
                            <mutable>False</mutable>
                            <input_type>number</input_type>
                            <default_value>0</default_value>
                            <values>-180;180;1</values>
                        </attribute>
                        <attribute>
                            <name>score</name>
                            <mutable>False</mutable>
                            <input_type>text</input_type>
                            <default_value/>
                            <values/>
                        </attribute>
                    </attributes>
                </label>
            </labels>
        </task>
    </meta>
    <image id="0" name="frame_000000.png" width="40" height="32">
        <polygon label="dynamic" source="auto" occluded="0" points="1,2;3" z_order="0">
            <attribute name="heading_deg">0</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
        <polygon label="dynamic" source="auto" occluded="0" points="21.00,13.00;21.00,14.00;25.00,14.00;25.00,13.00" z_order="0">
            <attribute name="heading_deg">180</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
        <polygon label="dynamic" source="auto" occluded="0" points="33.00,22.00;35.00,22.00;35.00,19.00;33.00,19.00" z_order="0">
            <attribute name="heading_deg">90</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
    </image>
    <image id="1" name="frame_000001.png" width="40" height="32">
        <polygon label="dynamic" source="auto" occluded="0" points="19.00,7.00;19.00,8.00;23.00,8.00;23.00,7.00" z_order="0">
            <attribute name="heading_deg">0</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
        <polygon label="dynamic" source="auto" occluded="0" points="17.00,13.00;17.00,14.00;21.00,14.00;21.00,13.00" z_order="0">
            <attribute name="heading_deg">180</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
        <polygon label="dynamic" source="auto" occluded="0" points="33.00,19.00;35.00,19.00;35.00,16.00;33.00,16.00" z_order="0">
            <attribute name="heading_deg">90</attribute>
            <attribute name="score">1.0000</attribute>
        </polygon>
    </image>
</annotations>
